//! Which of a URDF's moving joints are each leg's hip, knee and wheel: given by the user
//! (`--joint ROLE=NAME`, a scenario's `[robot.joints]`), else read from the joints' names
//! (`hip_l`, `left_knee_joint`, `lf0_Joint`...), else from the tree's shape (two chains of
//! three moving joints hanging from the root body).

use super::urdf::{MergedRobot, UrdfError};
use std::collections::BTreeMap;

/// A joint's role in the paper's model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Role {
    LeftHip,
    LeftKnee,
    LeftWheel,
    RightHip,
    RightKnee,
    RightWheel,
}

impl Role {
    /// Leg-major, hip to wheel: [`crate::sensors::JOINT_NAMES`]'s order.
    pub const ALL: [Role; 6] = [
        Role::LeftHip,
        Role::LeftKnee,
        Role::LeftWheel,
        Role::RightHip,
        Role::RightKnee,
        Role::RightWheel,
    ];

    /// The key a user writes (`--joint left_hip=NAME`, `[robot.joints] left_hip = "NAME"`).
    pub fn key(self) -> &'static str {
        ["left_hip", "left_knee", "left_wheel"]
            .into_iter()
            .chain(["right_hip", "right_knee", "right_wheel"])
            .nth(self.index())
            .unwrap_or("")
    }

    /// 0 left, 1 right.
    pub fn leg(self) -> usize {
        self.index() / 3
    }

    /// 0 hip, 1 knee, 2 wheel.
    pub fn joint(self) -> usize {
        self.index() % 3
    }

    fn index(self) -> usize {
        self as usize
    }

    fn from_parts(leg: usize, joint: usize) -> Role {
        Role::ALL[leg * 3 + joint]
    }

    /// The role a user's key names, or an error listing the keys.
    pub fn parse(key: &str) -> Result<Role, String> {
        Role::ALL
            .into_iter()
            .find(|r| r.key() == key)
            .ok_or_else(|| {
                let keys: Vec<&str> = Role::ALL.iter().map(|r| r.key()).collect();
                format!("unknown joint role `{key}`: allowed {}", keys.join(", "))
            })
    }
}

/// The six roles' joints: indices into [`MergedRobot::joints`], in [`Role::ALL`]'s order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Roles {
    pub joints: [usize; 6],
    /// How they were found, for the summary.
    pub found_by: FoundBy,
}

/// How [`Roles`] were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FoundBy {
    /// Every role from the names (given or matched).
    Names,
    /// From the tree: two chains of three moving joints from the root, sides by the hips' y.
    Structure,
}

/// The side a joint's name says: `left`/`right` anywhere, a lone `l`/`r` part (`hip_l`,
/// `l_wheel`), or a part such as `lf0`, `rb1` (a side letter, a letter for front or back, a
/// joint number).
fn side_of(name: &str) -> Option<usize> {
    let lower = name.to_ascii_lowercase();
    if lower.contains("left") {
        return Some(0);
    }
    if lower.contains("right") {
        return Some(1);
    }
    let side = parts(&lower).find_map(|p| match p.as_bytes() {
        [b'l'] => Some(0),
        [b'r'] => Some(1),
        [side, rest @ ..] if numbered(rest) => match side {
            b'l' => Some(0),
            b'r' => Some(1),
            _ => None,
        },
        _ => None,
    });
    side
}

/// A name's parts between `_`, `-`, `.` and spaces.
fn parts(lower: &str) -> impl Iterator<Item = &str> {
    lower.split(['_', '-', '.', ' ']).filter(|p| !p.is_empty())
}

/// `f0`, `b1`, `0`: an optional front/back letter and one digit.
fn numbered(rest: &[u8]) -> bool {
    matches!(rest, [d] | [b'f' | b'b' | b'h', d] if d.is_ascii_digit())
}

/// The joint a name says (0 hip, 1 knee, 2 wheel): the words (`hip`, `thigh`; `knee`, `calf`,
/// `shin`, `crus`, `shank`; `wheel`), else a numbered part (`lf0` hip, `lf1` knee). A hip
/// that says roll, yaw or abduction is not the pitch hip.
fn joint_of(name: &str) -> Option<usize> {
    let lower = name.to_ascii_lowercase();
    let has = |words: &[&str]| words.iter().any(|w| lower.contains(w));
    if has(&["roll", "yaw", "abad", "abduct", "fake"]) {
        return None;
    }
    if has(&["wheel"]) {
        return Some(2);
    }
    if has(&["knee", "calf", "shin", "crus", "shank"]) {
        return Some(1);
    }
    if has(&["hip", "thigh"]) {
        return Some(0);
    }
    let joint = parts(&lower).find_map(|p| match p.as_bytes() {
        [b'l' | b'r', rest @ ..] if numbered(rest) => {
            let digit = rest[rest.len() - 1] - b'0';
            (digit < 2).then_some(digit as usize)
        }
        _ => None,
    });
    joint
}

/// The roles: those `given` (role, joint name), the rest from the names, else (none given)
/// from the tree's shape; failing all, an error listing the moving joints seen and saying
/// how to give them.
pub fn find(robot: &MergedRobot, given: &BTreeMap<Role, String>) -> Result<Roles, UrdfError> {
    let index_of = |name: &str| robot.joints.iter().position(|j| j.name == name);
    let mut found: [Option<usize>; 6] = [None; 6];
    for (role, name) in given {
        let j = index_of(name).ok_or_else(|| {
            UrdfError::Joint(
                name.clone(),
                format!(
                    "given as {} but it is no moving joint of the file; its moving joints: {}",
                    role.key(),
                    moving_names(robot)
                ),
            )
        })?;
        found[role.index()] = Some(j);
    }
    let mut claims: BTreeMap<Role, Vec<usize>> = BTreeMap::new();
    for (j, joint) in robot.joints.iter().enumerate() {
        if found.contains(&Some(j)) {
            continue;
        }
        if let (Some(leg), Some(k)) = (side_of(&joint.name), joint_of(&joint.name)) {
            claims.entry(Role::from_parts(leg, k)).or_default().push(j);
        }
    }
    for (role, js) in &claims {
        if found[role.index()].is_some() {
            continue;
        }
        if let [j] = js[..] {
            found[role.index()] = Some(j);
        } else {
            let names: Vec<&str> = js.iter().map(|&j| robot.joints[j].name.as_str()).collect();
            return Err(UrdfError::Model(format!(
                "joints {} all look like {}. {}",
                names.join(", "),
                role.key(),
                how_to_give()
            )));
        }
    }
    if let Some(joints) = complete(found) {
        return Ok(Roles {
            joints,
            found_by: FoundBy::Names,
        });
    }
    if given.is_empty() {
        if let Some(joints) = by_structure(robot) {
            return Ok(Roles {
                joints,
                found_by: FoundBy::Structure,
            });
        }
    }
    let missing: Vec<&str> = Role::ALL
        .iter()
        .filter(|r| found[r.index()].is_none())
        .map(|r| r.key())
        .collect();
    Err(UrdfError::Model(format!(
        "no joint found for {}; the file's moving joints: {}. {}",
        missing.join(", "),
        moving_names(robot),
        how_to_give()
    )))
}

fn how_to_give() -> String {
    let keys: Vec<&str> = Role::ALL.iter().map(|r| r.key()).collect();
    format!(
        "Give each role with --joint ROLE=NAME (ROLE one of {}) or in the scenario's \
         [robot.joints]",
        keys.join(", ")
    )
}

fn moving_names(robot: &MergedRobot) -> String {
    let names: Vec<String> = robot
        .joints
        .iter()
        .map(|j| format!("{} ({:?})", j.name, j.kind).to_lowercase())
        .collect();
    names.join(", ")
}

fn complete(found: [Option<usize>; 6]) -> Option<[usize; 6]> {
    let mut out = [0; 6];
    for (o, f) in out.iter_mut().zip(found) {
        *o = f?;
    }
    Some(out)
}

/// Two chains of exactly three moving joints from the root body (hip, knee, wheel in order,
/// the wheel's body a leaf), left the one whose hip sits at the larger y.
fn by_structure(robot: &MergedRobot) -> Option<[usize; 6]> {
    let from = |body: usize| -> Vec<usize> {
        (0..robot.joints.len())
            .filter(|&j| robot.joints[j].parent == body)
            .collect()
    };
    let hips = from(0);
    let [a, b] = hips[..] else {
        return None;
    };
    let chain = |hip: usize| -> Option<[usize; 3]> {
        let [knee] = from(robot.joints[hip].child)[..] else {
            return None;
        };
        let [wheel] = from(robot.joints[knee].child)[..] else {
            return None;
        };
        from(robot.joints[wheel].child)
            .is_empty()
            .then_some([hip, knee, wheel])
    };
    let (ca, cb) = (chain(a)?, chain(b)?);
    let y = |j: usize| robot.joints[j].origin.translation.y;
    let (left, right) = if y(a) > y(b) { (ca, cb) } else { (cb, ca) };
    Some([left[0], left[1], left[2], right[0], right[1], right[2]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::urdf::read_merged;

    /// Two legs of three revolute joints named `names` (left hip, knee, wheel, then right),
    /// the hips at y = +-0.2.
    fn robot(names: [&str; 6]) -> MergedRobot {
        let mut links = String::from(r#"<link name="base"/>"#);
        let mut joints = String::new();
        for (i, n) in names.iter().enumerate() {
            let parent = if i % 3 == 0 {
                "base".to_string()
            } else {
                format!("l{}", i - 1)
            };
            let y = if i % 3 == 0 {
                if i < 3 {
                    0.2
                } else {
                    -0.2
                }
            } else {
                0.0
            };
            links += &format!(r#"<link name="l{i}"/>"#);
            joints += &format!(
                r#"<joint name="{n}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>
                   <origin xyz="0 {y} -0.1"/><axis xyz="0 1 0"/><limit effort="1" velocity="1"/></joint>"#
            );
        }
        read_merged(&format!(r#"<robot name="r">{links}{joints}</robot>"#)).unwrap()
    }

    fn names_of(m: &MergedRobot, r: &Roles) -> Vec<String> {
        r.joints.iter().map(|&j| m.joints[j].name.clone()).collect()
    }

    #[test]
    fn roles_are_read_from_the_usual_names() {
        for names in [
            ["hip_l", "knee_l", "wheel_l", "hip_r", "knee_r", "wheel_r"],
            [
                "left_hip_joint",
                "left_knee_joint",
                "left_wheel_joint",
                "right_hip_joint",
                "right_knee_joint",
                "right_wheel_joint",
            ],
            [
                "lf0_Joint",
                "lf1_Joint",
                "l_wheel_Joint",
                "rf0_Joint",
                "rf1_Joint",
                "r_wheel_Joint",
            ],
            [
                "L_thigh", "L_calf", "L_wheel", "R_thigh", "R_calf", "R_wheel",
            ],
        ] {
            // listed in a shuffled order: the roles come from the names, not the order
            let shuffled = [names[4], names[0], names[2], names[5], names[1], names[3]];
            let m = robot(shuffled);
            let r = find(&m, &BTreeMap::new()).unwrap();
            assert_eq!(r.found_by, FoundBy::Names, "{names:?}");
            assert_eq!(names_of(&m, &r), names, "{names:?}");
        }
    }

    /// Names that say nothing: the tree's two chains of three, left by the hip's y.
    #[test]
    fn names_that_say_nothing_fall_back_to_the_tree() {
        let m = robot(["j1", "j2", "j3", "j4", "j5", "j6"]);
        let r = find(&m, &BTreeMap::new()).unwrap();
        assert_eq!(r.found_by, FoundBy::Structure);
        assert_eq!(names_of(&m, &r), ["j1", "j2", "j3", "j4", "j5", "j6"]);
    }

    /// Given roles win; a role given for a joint that does not exist is named with the file's
    /// joints; roles that cannot be found list the joints and say `--joint`.
    #[test]
    fn given_roles_win_and_failures_say_how_to_give_them() {
        let m = robot(["a", "b", "c", "d", "e", "f"]);
        let given: BTreeMap<Role, String> = Role::ALL
            .iter()
            .zip(["d", "e", "f", "a", "b", "c"])
            .map(|(r, n)| (*r, n.to_string()))
            .collect();
        let r = find(&m, &given).unwrap();
        assert_eq!(names_of(&m, &r), ["d", "e", "f", "a", "b", "c"]);
        let bad = BTreeMap::from([(Role::LeftHip, "nope".to_string())]);
        let e = find(&m, &bad).unwrap_err().to_string();
        assert!(e.contains("`nope`") && e.contains("left_hip"), "{e}");
        // one role given, the rest unnamed: no guess from the tree
        let one = BTreeMap::from([(Role::LeftHip, "a".to_string())]);
        let e = find(&m, &one).unwrap_err().to_string();
        assert!(
            e.contains("no joint found for left_knee")
                && e.contains("a (revolute)")
                && e.contains("--joint ROLE=NAME"),
            "{e}"
        );
        assert_eq!(Role::parse("right_knee"), Ok(Role::RightKnee));
        assert!(Role::parse("tail").unwrap_err().contains("left_hip"));
    }
}
