//! The input edge: the job document as it travels ([`wire`]), the built-in presets, the
//! preset merge ([`merge`]), validation into the SI domain ([`validate`]) and the
//! canonical document that is stored and run ([`canonical`]). Nothing past this module
//! sees a wire type, except the report, which echoes settings as the document gave them.

pub mod canonical;
pub mod de;
pub mod design;
pub mod error;
pub mod merge;
pub mod presets;
pub mod ranges;
pub mod validate;
pub mod wire;

pub use canonical::canonical;
pub use error::{Rule, ValidationError, Violation};
pub use merge::{merge_patch, parse_json, resolve};
pub use validate::{Limits, Validated, validate};
pub use wire::JobDocument;
