//! Golden tests of the CLI's stderr for the `.par` messages a new user meets: each file is the
//! planar 2R fixture with one edit, and the whole stderr of `resgen` must be exactly the message
//! (so a message that drifts, or a second message that appears, fails).

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Runs `resgen args…` on the fixture edited by `edits` (written as `name` in a temp dir, and
/// run from that dir so the message names the file alone); returns (exit code, stderr).
fn run(name: &str, edits: &[(&str, &str)], args: &[&str]) -> (Option<i32>, String) {
    let fixture = root().join("runtime/tests/par/planar2r.par");
    let mut text = std::fs::read_to_string(fixture).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join(name), text).unwrap();
    std::fs::write(dir.path().join("s.json"), r#"{"samples":[{"q":[0,0],"qd":[0,0],"qdd":[0,0]}]}"#).unwrap();
    std::fs::write(dir.path().join("one.json"), r#"{"samples":[{"q":[0],"qd":[0],"qdd":[0]}]}"#).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_resgen")).current_dir(dir.path()).args(args).output().unwrap();
    (out.status.code(), String::from_utf8(out.stderr).unwrap())
}

#[test]
fn a_parameter_in_a_joint_slot_is_named_in_the_hint() {
    let got = run("slot.par", &[("theta = {th1,th2}", "theta = {th1,-a + th2}")], &["info", "slot.par"]);
    let want = "error: slot.par: key theta, index 2: `-a + th2` has several symbols without a value (`a`, `th2`): \
                only the joint variable may stay symbolic; `th2` is the joint variable; give the others values: \
                --param a=VALUE\n";
    assert_eq!(got, (Some(1), want.to_string()));
}

#[test]
fn a_closed_loop_type_without_cut_joints_says_what_is_missing() {
    let got = run("loop.par", &[("Type = 0", "Type = 2")], &["info", "loop.par"]);
    let want = "error: loop.par: key Type: Type = 2 (closed loop) but NJ = NL = 2: the file has no cut joint; give the \
                cut joints (NJ > NL) and their closing frames, or set Type to 0 or 1\n";
    assert_eq!(got, (Some(1), want.to_string()));
}

#[test]
fn a_closed_loop_robot_where_an_open_tree_is_needed_is_named_as_such() {
    // The 2R arm closed by a cut joint on link 2 that meets the base: `identify` models open trees.
    let edits = [
        ("NJ = 2", "NJ = 3"),
        ("NF = 2", "NF = 4"),
        ("Type = 0", "Type = 2"),
        ("ant = {0,1}", "ant = {0,1,2,0}"),
        ("sigma = {0,0}", "sigma = {0,0,0,2}"),
        ("mu = {1,1}", "mu = {1,0,0,0}"),
        ("d = {0,0.5}", "d = {0,0.5,0.5,0.6}"),
        ("theta = {th1,th2}", "theta = {th1,th2,th3,0}"),
        ("gamma = {0,0}", "gamma = {0,0,0,0}"),
        ("b = {0,0}", "b = {0,0,0,0}"),
        ("alpha = {0,0}", "alpha = {0,0,0,0}"),
        ("r = {0,0}", "r = {0,0,0,0}"),
    ];
    let got = run("loop.par", &edits, &["excite", "loop.par", "--out", "x.csv"]);
    let want = "error: loop.par: robot: a closed-loop structure (1 cut joint(s): th3) where an open tree is needed; use \
                a command that models closed loops (resgen info, eval, simulate, detect, generate); see README \"Closed \
                loops\"\n";
    assert_eq!(got, (Some(1), want.to_string()));
}

#[test]
fn the_floating_base_message_says_what_to_change() {
    let got = run("floating.par", &[("Type = 0", "Type = 0\nis_floating = 1")], &["info", "floating.par"]);
    let want = "error: floating.par: key is_floating: a floating or mobile base is not supported: resgen models \
                fixed-base robots only; to model the robot with its base fixed in the world (placed by Z), set \
                is_floating = 0 and is_mobile = 0 and delete the first value of every per-link list (XX … M, IA, FV, \
                FS, FX … CZ): with a floating base openSYMORO writes NL + 1 of them, the first for the base (link 0), \
                whose motion resgen does not model\n";
    assert_eq!(got, (Some(1), want.to_string()));
}

#[test]
fn a_passive_joint_warning_says_what_it_means() {
    let got = run("passive.par", &[("mu = {1,1}", "mu = {1,0}")], &["eval", "passive.par", "--samples", "s.json"]);
    let want = "warning: joint \"th2\": passive (mu = 0, frame 2): no actuator drives it, so the observers and the \
                simulator give it no motor torque (eval still reports the torque its motion takes)\n";
    assert_eq!(got, (Some(0), want.to_string()));
}

#[test]
fn many_missing_symbols_point_to_a_parameter_file() {
    let edits = [("d = {0,0.5}", "d = {P1,P2}"), ("b = {0,0}", "b = {P3,P4}")];
    let got = run("many.par", &edits, &["info", "many.par"]);
    let want = "error: many.par: key b, index 1: symbol `P3` has no value (nor do `P4` (key b, index 2), `P1` (key d, \
                index 1), `P2` (key d, index 2)); give the 4 symbols values in a parameter file, --param-file FILE \
                with one `NAME = VALUE` line each (or with --param NAME=VALUE)\n";
    assert_eq!(got, (Some(1), want.to_string()));
}

#[test]
fn flexible_joints_are_read_not_ignored() {
    // openSYMORO writes eta and k in every file: rigid joints give no message at all.
    let rigid = [("mu = {1,1}", "mu = {1,1}\neta = {0,0}\nk = {0,0}")];
    assert_eq!(run("rigid.par", &rigid, &["eval", "rigid.par", "--samples", "s.json"]), (Some(0), String::new()));
    let flexible = [("mu = {1,1}", "mu = {1,1}\neta = {1,0}\nk = {500,0}")];
    let got = run("flex.par", &flexible, &["info", "flex.par"]);
    let want = "error: flex.par: key eta: 1 joint(s) are flexible (eta = 1) and 1 rigid (th2): resgen's elastic-joint \
                model makes every moving joint elastic; give the rigid joints eta = 1 with a large stiffness k (a \
                stiff spring), or set every eta to 0\n";
    assert_eq!(got, (Some(1), want.to_string()));
}

#[test]
fn a_constant_theta_fixes_the_frame_and_says_how_to_keep_it_moving() {
    // SYMORO+ reads a number in a revolute joint's theta as a constant angle: one degree of freedom
    // is left (the samples file `one.json` has one joint).
    let edits = [("theta = {th1,th2}", "theta = {th1,0.3}")];
    let got = run("constant.par", &edits, &["eval", "constant.par", "--samples", "one.json"]);
    let want = "warning: key theta, index 2: `0.3` is a constant, so frame 2 is fixed at θ = 0.3 (a constant in the \
                joint variable's place, as SYMORO+ reads it); for a moving joint with that offset write `th2 + 0.3`\n";
    assert_eq!(got, (Some(0), want.to_string()));
}

#[test]
fn external_wrenches_are_applied_and_say_so() {
    let edits = [(
        "G = {0,-9.81,0}",
        "G = {0,-9.81,0}\nFX = {0,2}\nFY = {0,0}\nFZ = {0,0}\nCX = {0,0}\nCY = {0,0}\nCZ = {0,F2}",
    )];
    let got = run("wrench.par", &edits, &["eval", "wrench.par", "--samples", "s.json"]);
    let want = "warning: keys FX FY FZ CX CY CZ: external wrenches on link(s) 2 are applied: constant wrenches the links \
                exert on their environment (openSYMORO's convention: force and moment in the link's frame, moment about \
                its origin); eval's tau includes their joint torque Jᵀw, the simulator applies them and the observers \
                take them as known\n\
                warning: keys FX FY FZ CX CY CZ: external forces and moments without a value (CZ = F2 at index 2) are \
                taken as 0; give them values with --param to apply them as known wrenches\n";
    assert_eq!(got, (Some(0), want.to_string()));
}
