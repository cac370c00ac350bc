//! Pre-alignment of the two photographs before flow (paper §2, DESIGN §2.1–2.2): a colour
//! correction LUT so brightness constancy holds, and a registration homography that removes the
//! camera rotation while leaving parallax intact.

pub mod colour;
pub mod colour_refine;
pub mod essential;
pub mod homography;
pub mod register;

pub use colour::{ChannelFit, ColourMode, ColourResult, ColourTarget, Histograms, Lut};
pub use colour_refine::{ColourPlan, ColourRefine, JointHistograms};
pub use homography::{homography_at, read_homography, write_homography};
pub use register::{FittedModel, RegisterMode, RegisterModel, RegisterParams, Registration};
