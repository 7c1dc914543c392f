//! Signal components (controllers, reference generators).

mod pid;

use super::ComponentDef;

/// Every signal component.
pub static ALL: &[&ComponentDef] = &[&pid::PID];
