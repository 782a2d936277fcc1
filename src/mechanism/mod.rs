//! Kinematics of the two crank-rockers and the shaking wrench they put on the block.

pub mod bodies;
pub mod cache;
pub mod coordinates;
pub mod evaluation;
pub mod fourbar;
pub mod placement;
pub mod profile;
pub mod qr;
pub mod rms;
pub mod wrench;

pub use coordinates::{ColumnLayout, Slot};
pub use evaluation::{Evaluations, ProfileEvaluation};
pub use fourbar::FourBarState;
pub use placement::Frame;
pub use profile::CrankMotion;
pub use rms::{RmsForms, RmsValues};
pub use wrench::Decomposition;
