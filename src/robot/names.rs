//! The scene's role names against the URDF's. A URDF made by xacro for ROS 2 often keeps an
//! argument as a prefix of its names (TurtleBot3: `${namespace}wheel_left_joint`), and another
//! version of the same file has none (`wheel_left_joint`): a leading `${...}` placeholder,
//! on either side, matches no prefix, so that one scene maps both forms.

use super::RobotSpec;

/// `name` without a leading `${...}` placeholder.
fn without_placeholder(name: &str) -> &str {
    name.strip_prefix("${")
        .and_then(|rest| rest.find('}').map(|end| &rest[end + 1..]))
        .unwrap_or(name)
}

/// The URDF name that `wanted` stands for: itself where the URDF has it, else the one name
/// equal to it with placeholders left out; `None` if there is none, or more than one.
fn matching<'a>(wanted: &str, names: &[&'a str]) -> Option<&'a str> {
    if let Some(exact) = names.iter().find(|n| **n == wanted) {
        return Some(exact);
    }
    let bare = without_placeholder(wanted);
    let mut found = names.iter().filter(|n| without_placeholder(n) == bare);
    match (found.next(), found.next()) {
        (Some(one), None) => Some(one),
        _ => None,
    }
}

/// `spec` with its wheel joints and caster link named as the URDF names them; a name that
/// matches nothing is left as it is, for the URDF checks to report.
pub(super) fn matched_to(spec: &RobotSpec, robot: &urdf_rs::Robot) -> RobotSpec {
    let joints: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
    let links: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let name = |wanted: &str, names: &[&str]| {
        matching(wanted, names).map_or_else(|| wanted.to_string(), str::to_string)
    };
    RobotSpec {
        wheel_right_joint: name(&spec.wheel_right_joint, &joints),
        wheel_left_joint: name(&spec.wheel_left_joint, &joints),
        caster_link: name(&spec.caster_link, &links),
        ..spec.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_placeholder_prefix_on_either_side_matches_no_prefix() {
        let plain = ["wheel_left_joint", "wheel_right_joint"];
        let prefixed = [
            "${namespace}wheel_left_joint",
            "${namespace}wheel_right_joint",
        ];
        assert_eq!(
            matching("${namespace}wheel_left_joint", &plain),
            Some("wheel_left_joint")
        );
        assert_eq!(
            matching("wheel_left_joint", &prefixed),
            Some("${namespace}wheel_left_joint")
        );
        assert_eq!(
            matching("${ns}wheel_left_joint", &prefixed),
            Some("${namespace}wheel_left_joint")
        );
        assert_eq!(matching("wheel_left", &plain), None);
        // Two candidates: no guess.
        let both = ["${a}wheel_left_joint", "${b}wheel_left_joint"];
        assert_eq!(matching("wheel_left_joint", &both), None);
        // An exact name wins over a placeholder match.
        let mixed = ["wheel_left_joint", "${namespace}wheel_left_joint"];
        assert_eq!(
            matching("${namespace}wheel_left_joint", &mixed),
            Some("${namespace}wheel_left_joint")
        );
        assert_eq!(without_placeholder("${unclosed"), "${unclosed");
    }
}
