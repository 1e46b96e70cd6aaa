//! On the robot (docs/math.md §4, Mrva 2015): body leveling over a least-squares plane
//! through the feet (single and batch), leg kinematics, and the ground-contact detector.

pub mod contact;
pub mod kinematics;
pub mod leveling;
pub mod leveling_batch;
