//! A learner put back together from a saved store (restarts of the ROS node).

use super::Learner;
use crate::core::forgetting::StoreParts;
use crate::core::params::LearnerValidParams;

impl Learner {
    /// A learner over a store rebuilt from `parts`, with `observations`
    /// learned so far and no tree yet (build one with [`Learner::rebuild`]).
    pub fn from_parts(
        parts: StoreParts,
        observations: u64,
        params: LearnerValidParams,
    ) -> Result<Self, String> {
        let (store, improved) = parts.restore()?;
        Ok(Self {
            params,
            store,
            improved,
            tree: super::LazyTree::default(),
            since_snapshot: 0,
            observations,
        })
    }
}
