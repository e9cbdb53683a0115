//! The links that hear one endpoint group's broadcast telemetry: every TCP connection and UDP
//! socket of the group while it is open. A vehicle's default schedule goes to those of them that
//! have no schedule of their own; when there is none (no client yet, or every client set its own
//! rates, as QGroundControl and MAVProxy do), the default streams still move on in time but are
//! not built, encoded or sent: nobody would read them.

use std::sync::{Arc, RwLock};

use super::routes::LinkId;

/// The open links of one endpoint group.
#[derive(Debug, Default)]
pub struct Listeners {
    links: RwLock<Arc<[LinkId]>>,
}

impl Listeners {
    /// Link `l` opened.
    pub fn add(&self, l: LinkId) {
        self.update(|v| v.push(l));
    }

    /// Link `l` closed.
    pub fn remove(&self, l: LinkId) {
        self.update(|v| v.retain(|&k| k != l));
    }

    /// The links open now (shared: links open and close rarely, telemetry ticks often).
    pub fn now(&self) -> Arc<[LinkId]> {
        match self.links.read() {
            Ok(l) => l.clone(),
            Err(p) => p.into_inner().clone(),
        }
    }

    fn update(&self, f: impl FnOnce(&mut Vec<LinkId>)) {
        let mut guard = match self.links.write() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        let mut v = guard.to_vec();
        f(&mut v);
        *guard = v.into();
    }
}

/// Whether any of the open `links` takes the default schedule: one that is not among the
/// `custom` links (those with a schedule of their own).
pub fn default_heard(links: &[LinkId], custom: &[LinkId]) -> bool {
    links.iter().any(|l| !custom.contains(l))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_heard_while_an_open_link_has_no_rates_of_its_own() {
        let g = Listeners::default();
        assert!(!default_heard(&g.now(), &[]), "no link yet");
        g.add(3);
        g.add(5);
        assert!(default_heard(&g.now(), &[]));
        assert!(default_heard(&g.now(), &[3]), "link 5 takes the default");
        assert!(
            !default_heard(&g.now(), &[3, 5]),
            "both set their own rates"
        );
        g.remove(5);
        assert!(!default_heard(&g.now(), &[3]));
        assert_eq!(&*g.now(), &[3]);
    }
}
