//! Control design against the thesis: ranks, robust placement, the block design's reproduction
//! of the printed K, the printed K's real eigenvalues, and LQR.

use coaxsim::control::analysis::pole_error;
use coaxsim::control::gains::{
    block_design, closed_loop_eigenvalues, hover_jacobian, hover_linearisation, knv_design,
    linear_model, lqr_design, thesis_matlab, thesis_printed,
};
use coaxsim::control::lqr::riccati_residual;
use coaxsim::model::Params;
use nalgebra::{Complex, DMatrix, DVector};

const POLES: [f64; 6] = [-1.5, -1.6, -1.7, -1.8, -1.9, -2.0];

#[test]
fn ranks_are_six_and_jacobian_matches_closed_form() {
    let p = Params::default();
    let lin = linear_model(&p);
    assert_eq!((lin.ctrb_rank, lin.obsv_rank), (6, 6));
    // With the thesis's C of eq 3.14 (y1 = x + theta, y2 = y) it is observable too, as the
    // thesis says (rank(Q) = 6); measuring y alone would not be.
    assert_eq!(lin.obsv_rank_thesis_c, 6);
    let c = coaxsim::control::gains::thesis_output_matrix();
    assert_eq!(
        c.row(0).iter().copied().collect::<Vec<_>>(),
        [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    );
    let y_only = c.rows(1, 1).into_owned();
    let q = coaxsim::control::analysis::obsv(&lin.a, &y_only);
    assert_eq!(coaxsim::control::analysis::rank(&q), 2);
    let (a, b) = hover_linearisation(&p);
    let (an, bn) = hover_jacobian(&p);
    assert!((a - an).amax() < 1e-6 && (b - bn).amax() < 1e-6);
}

#[test]
fn knv_places_the_thesis_poles() {
    let lin = linear_model(&Params::default());
    let (k, pl) = knv_design(&lin, &POLES).unwrap();
    let err = pole_error(&closed_loop_eigenvalues(&lin, &k), &POLES);
    assert!(err < 1e-6, "pole error {err:e}");
    assert!(pl.eigvec_cond.is_finite() && pl.eigvec_cond >= 1.0);
}

#[test]
fn block_design_reproduces_the_unique_entries_of_the_thesis_k() {
    let p = Params::default();
    let lin = linear_model(&p);
    let k = block_design(&lin, [-1.6, -1.8], [-1.5, -1.7, -1.9, -2.0]).unwrap();
    assert!(pole_error(&closed_loop_eigenvalues(&lin, &k), &POLES) < 1e-6);
    let printed = thesis_printed();
    // ψ row: rounds to the printed digits (three decimals).
    for j in 0..6 {
        let r = (k[(1, j)] * 1000.0).round() / 1000.0;
        assert!(
            (r - printed[(1, j)]).abs() < 1e-12,
            "psi row [{j}]: {} vs {}",
            k[(1, j)],
            printed[(1, j)]
        );
    }
    // Ft row y entries: m·p1·p2 = 2.592 and −m(p1+p2) = 3.06 exactly; the thesis prints MATLAB's
    // 2.5931 and 3.0606 (one unit in the last printed digit away; see docs/control.md for why).
    assert!((k[(0, 2)] - 2.592).abs() < 1e-9 && (k[(0, 3)] - 3.06).abs() < 1e-9);
    assert!((k[(0, 2)] - printed[(0, 2)]).abs() <= 0.001 + 1e-9);
    assert!((k[(0, 3)] - printed[(0, 3)]).abs() <= 0.001 + 1e-9);
    // The eigenvalue-neutral Ft-row x/θ entries are zero here and large in MATLAB's K.
    let matlab = thesis_matlab();
    for j in [0, 1, 4, 5] {
        assert_eq!(k[(0, j)], 0.0);
        assert!(matlab[(0, j)].abs() > 2.0);
    }
}

#[test]
fn thesis_matlab_k_places_the_poles_and_the_printed_k_does_not() {
    let lin = linear_model(&Params::default());
    let e = closed_loop_eigenvalues(&lin, &thesis_matlab());
    assert!(pole_error(&e, &POLES) < 1e-6, "{e:?}");
    let e = closed_loop_eigenvalues(&lin, &thesis_printed());
    let expect = [
        Complex::new(-2.792, 0.0),
        Complex::new(-1.804, 0.0),
        Complex::new(-1.647, -0.912),
        Complex::new(-1.647, 0.912),
        Complex::new(-1.597, 0.0),
        Complex::new(-1.0015, 0.0),
    ];
    for x in expect {
        let d = e
            .iter()
            .map(|v| (v - x).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1.5e-3, "{x} not among {e:?}");
    }
}

#[test]
fn lqr_solves_the_riccati_equation() {
    let p = Params::default();
    let lin = linear_model(&p);
    let q = [1.0, 2.0, 3.0, 1.0, 10.0, 1.0];
    let r = [1.0, 100.0];
    let (k, sol) = lqr_design(&lin, &p, q, r).unwrap();
    let qm = DMatrix::from_diagonal(&DVector::from_column_slice(&q));
    let rm = DMatrix::from_diagonal(&DVector::from_column_slice(&r));
    let res = riccati_residual(&lin.a, &lin.b, &qm, &rm, &sol.p).norm();
    assert!(res < 1e-9, "residual {res:e}");
    assert!(sol.residual < 1e-9);
    // K = R⁻¹BᵀP, P symmetric positive definite, closed loop stable.
    let kk = rm.try_inverse().unwrap() * lin.b.transpose() * &sol.p;
    assert!((DMatrix::from_column_slice(2, 6, k.as_slice()) - kk).amax() < 1e-12);
    assert!((&sol.p - sol.p.transpose()).amax() < 1e-9);
    assert!(sol
        .p
        .clone()
        .symmetric_eigenvalues()
        .iter()
        .all(|v| *v > 0.0));
    assert!(closed_loop_eigenvalues(&lin, &k).iter().all(|e| e.re < 0.0));
}

#[test]
fn computed_gain_follows_the_design_chosen_in_the_parameters() {
    use coaxsim::control::gains::resolve;
    use coaxsim::control::GainSpec;
    let mut p = Params::default();
    let poles = resolve(&GainSpec::Computed, &p).unwrap();
    let lin = linear_model(&p);
    assert_eq!(
        poles,
        block_design(&lin, p.controller.poles_y, p.controller.poles_xtheta).unwrap()
    );
    let text =
        coaxsim::model::params::DEFAULT_TOML.replace("design = \"poles\"", "design = \"lqr\"");
    p = Params::from_toml(&text).unwrap();
    let k = resolve(&GainSpec::Computed, &p).unwrap();
    let (want, sol) = lqr_design(&lin, &p, p.controller.lqr_q, p.controller.lqr_r).unwrap();
    assert_eq!(k, want);
    assert!(sol.residual < 1e-9);
    assert!(closed_loop_eigenvalues(&lin, &k).iter().all(|e| e.re < 0.0));
    let bad =
        coaxsim::model::params::DEFAULT_TOML.replace("design = \"poles\"", "design = \"magic\"");
    assert!(Params::from_toml(&bad)
        .unwrap_err()
        .to_string()
        .contains("design"));
}
