#!/usr/bin/env bash
# From the shipped test-stand recordings (made by the simulator) to a flown replay: the thrust
# fit and its parameter file, Table 4.1's transfer functions, the gain for the fitted vehicle,
# and Fig 4.1 flown with it. Outputs go to out/fit/. Run from the repository's top directory.
set -euo pipefail
cargo build --release --quiet
coaxsim=target/release/coaxsim
data=scripts/fit_data
"$coaxsim" fit thrust "$data/thrust_stand.csv" --out out/fit/my_vehicle.toml --plot out/fit/thrust.png
"$coaxsim" fit tf "$data/tf_estimation.csv" --validate "$data/tf_validation.csv" --plot out/fit/tf.png
"$coaxsim" --params out/fit/my_vehicle.toml gains
"$coaxsim" --params out/fit/my_vehicle.toml replay scripts/scenarios/thesis_fig4_1_6dof.toml --out out/fit/fig4_1 --plot
