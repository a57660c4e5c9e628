//! The robot selection flags that `tt robot` and `tt ik` share.

use super::error::{rob_err, usage};
use anyhow::Result;
use clap::Args;
use robotics::robot::Robot;
use std::collections::HashMap;

/// Which robot: shared by `tt robot` and `tt ik train`.
#[derive(Args, Debug, Clone)]
pub struct RobotSel {
    /// A built-in robot (panda, ur10, planar2..planar7) or a URDF file.
    #[arg(long, default_value = "panda")]
    pub robot: String,
    /// Tip link (default: the robot's; for a URDF file the end of its longest chain).
    #[arg(long)]
    pub tip: Option<String>,
    /// Joint limits for a URDF file, NAME=LO:HI, comma-separated (needed for joints whose
    /// URDF has no limits; overrides the file's).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub joint_limits: Vec<String>,
}

impl RobotSel {
    /// The limits as a map, and as a list for model files.
    pub fn limits(&self) -> Result<Vec<(String, f64, f64)>> {
        self.joint_limits
            .iter()
            .map(|s| {
                let bad = || usage(format!("--joint-limits: `{s}` is not NAME=LO:HI"));
                let (name, range) = s.split_once('=').ok_or_else(bad)?;
                let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
                let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
                let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(usage(format!(
                        "--joint-limits: `{s}` is empty or inverted; give LO < HI"
                    )));
                }
                Ok((name.trim().to_string(), lo, hi))
            })
            .collect()
    }

    /// Load the robot.
    pub fn load(&self) -> Result<Robot> {
        let limits: HashMap<String, (f64, f64)> = self
            .limits()?
            .into_iter()
            .map(|(n, lo, hi)| (n, (lo, hi)))
            .collect();
        Robot::load(&self.robot, self.tip.as_deref(), &limits).map_err(rob_err)
    }
}
