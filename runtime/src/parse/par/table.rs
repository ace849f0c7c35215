//! The robot's table as a `.par` file gives it: sizes and structure (`NL NJ NF Type is_floating
//! is_mobile`), the Khalil–Kleinfinger columns of every frame (`ant sigma mu gamma b alpha d theta
//! r`) with its joint variable (a constant in the joint slot fixes the frame), the inertial and
//! drive columns and the external wrench (`FX … CZ`) of every link, and the base keys (`W0 WP0 V0
//! VP0 G Z`); then the check that every symbol other than a joint variable has a value.
//!
//! Fixed bases only: floating or mobile bases are rejected here with an explanation. Closed loops
//! (`Type = 2`) have `NF = 2·NJ − NL` frames: `1..=NL` the tree, `NL+1..=NJ` the cut joints,
//! `NJ+1..=NF` their closing frames (`sigma = 2`).

use std::collections::{BTreeMap, BTreeSet};

use super::MAX_LINKS;
use super::eval::Affine;
use super::read::{BASE_KEYS, DRIVE_KEYS, INERTIA_KEYS, JOINT_KEYS, Reader, WRENCH_KEYS, element};
use super::syntax::Item;
use crate::ModelError;
use crate::error::Warning;
use crate::spatial::{Force, Real};

/// Everything the lowering needs, read and checked.
pub(super) struct Table {
    pub(super) sizes: Sizes,
    pub(super) frames: Frames,
    pub(super) inertial: Inertial,
    pub(super) base: BaseKeys,
}

/// Reads the table out of the entries, in the order that decides which error is reported first:
/// sizes, geometry, inertia and drive, base keys, then symbols without a value.
///
/// # Errors
/// [`ModelError::Invalid`] naming the key (and 1-based index) at fault.
pub(super) fn read(r: &mut Reader) -> Result<Table, ModelError> {
    let sizes = sizes(r)?;
    let frames = frames(r, sizes.nf)?;
    let inertial = inertial(r, sizes.n, sizes.nj)?;
    let base = base(r)?;
    values_given(r, &frames.vars)?;
    Ok(Table { sizes, frames, inertial, base })
}

/// Numbers of links, joints and frames, and the declared structure.
pub(super) struct Sizes {
    /// `NL`, the number of links (and of tree joints, frames `1..=NL`).
    pub(super) n: usize,
    /// `NJ`: `NL` tree joints plus `B = NJ − NL` cut joints (frames `NL+1..=NJ`).
    pub(super) nj: usize,
    /// `NF = 2·NJ − NL`: the closing frames are `NJ+1..=NF`, frame `NJ + l` closing cut joint `NL + l`.
    pub(super) nf: usize,
    /// `Type`: 0 simple chain, 1 tree, 2 closed loop (when given).
    pub(super) structure: Option<i64>,
}

impl Sizes {
    /// Number of loops `B`.
    pub(super) fn loops(&self) -> usize {
        self.nj - self.n
    }
}

fn sizes(r: &Reader) -> Result<Sizes, ModelError> {
    let Some(nl) = r.scalar_int("NL")? else {
        return Err(r.invalid(
            "key NL",
            "missing: the number of links is required",
            "add a line `NL = <number of links>`",
        ));
    };
    let Some(nj) = r.scalar_int("NJ")? else {
        return Err(r.invalid(
            "key NJ",
            "missing: the number of joints is required",
            "add a line `NJ = <number of joints>`",
        ));
    };
    if nl < 1 || nl > MAX_LINKS as i64 {
        return Err(r.invalid("key NL", format!("NL = {nl} is out of range"), format!("give 1 ≤ NL ≤ {MAX_LINKS}")));
    }
    let structure = r.scalar_int("Type")?;
    if let Some(t) = structure.filter(|t| !(0..=2).contains(t)) {
        return Err(r.invalid(
            "key Type",
            format!("Type = {t} is unknown"),
            "use 0 (simple chain), 1 (tree) or 2 (closed loop)",
        ));
    }
    let closed = structure == Some(2);
    if nj < nl || nj > 2 * nl {
        return Err(r.invalid(
            "key NJ",
            format!(
                "NJ = {nj} with NL = {nl}: every link needs a joint, and each cut joint (NJ − NL of them) closes a loop"
            ),
            "give NL ≤ NJ ≤ 2·NL (NJ = NL for an open tree)",
        ));
    }
    if nj > nl && !closed {
        return Err(r.invalid(
            "key NJ",
            format!("NJ = {nj} > NL = {nl} describes {} cut joint(s) of a closed loop, but Type is not 2", nj - nl),
            "set Type = 2 for a closed-loop structure, or NJ = NL for an open tree",
        ));
    }
    if nj == nl && closed {
        return Err(r.invalid(
            "key Type",
            format!("Type = 2 (closed loop) but NJ = NL = {nl}: the file has no cut joint"),
            "give the cut joints (NJ > NL) and their closing frames, or set Type to 0 or 1",
        ));
    }
    let nf_expected = 2 * nj - nl;
    if let Some(nf) = r.scalar_int("NF")?.filter(|nf| *nf != nf_expected) {
        return Err(r.invalid(
            "key NF",
            format!("NF = {nf}, but NF = 2·NJ − NL = {nf_expected}"),
            format!("set NF = {nf_expected}"),
        ));
    }
    for key in ["is_floating", "is_mobile"] {
        if r.scalar_bool(key)? {
            return Err(r.invalid(
                format!("key {key}"),
                "a floating or mobile base is not supported: resgen models fixed-base robots only",
                "to model the robot with its base fixed in the world (placed by Z), set is_floating = 0 and \
                 is_mobile = 0 and delete the first value of every per-link list (XX … M, IA, FV, FS, FX … CZ): \
                 with a floating base openSYMORO writes NL + 1 of them, the first for the base (link 0), whose \
                 motion resgen does not model",
            ));
        }
    }
    Ok(Sizes { n: nl as usize, nj: nj as usize, nf: nf_expected as usize, structure })
}

/// The geometric parameters of every frame `j` (index `j − 1`).
pub(super) struct Frames {
    /// Antecedent frame, `< j` (0 = the base).
    pub(super) ants: Vec<usize>,
    /// 0 revolute, 1 prismatic, 2 fixed: as the file gives it, except that a frame whose joint
    /// slot holds a constant is fixed (2, see `constant_slot`).
    pub(super) sigma: Vec<i64>,
    /// Whether frame `j` is fixed because its joint slot (θ of `sigma = 0`, `r` of `sigma = 1`)
    /// holds a constant rather than a joint variable.
    pub(super) constant_slot: Vec<bool>,
    /// 1 actuated, 0 passive.
    pub(super) mu: Vec<i64>,
    pub(super) gamma: Vec<Real>,
    pub(super) b: Vec<Real>,
    pub(super) alpha: Vec<Real>,
    pub(super) d: Vec<Real>,
    /// θ where it is a constant (prismatic and fixed frames; 0 for revolute ones, see `vars`).
    pub(super) theta: Vec<Real>,
    /// `r` where it is a constant (revolute and fixed frames; 0 for prismatic ones, see `vars`).
    pub(super) r: Vec<Real>,
    /// What the joint slot holds.
    pub(super) vars: Vec<JointVar>,
}

impl Frames {
    /// Why frame `j` (index) is fixed, for messages: `sigma = 2`, or a constant in its joint slot.
    pub(super) fn fixed_why(&self, j: usize) -> &'static str {
        if self.constant_slot[j] { "its joint slot holds a constant" } else { "sigma = 2" }
    }
}

/// Joint variable read from the joint slot (θ of a revolute, `r` of a prismatic joint).
pub(super) struct JointVar {
    /// Value of the slot at `q = 0`.
    pub(super) offset: Real,
    /// The variable's symbol and its coefficient (±1), if any.
    pub(super) symbol: Option<(String, Real)>,
}

fn frames(r: &mut Reader, n: usize) -> Result<Frames, ModelError> {
    let ants = antecedents(r, n)?;
    let mut sigma = r.small_ints("sigma", n, &[0, 1, 2], 0, "joint type (0 revolute, 1 prismatic, 2 fixed)")?;
    let mu = r.small_ints("mu", n, &[0, 1], 1, "actuation flag (1 actuated, 0 passive)")?;
    let gamma = r.numbers("gamma", n, "NF", 0.0)?;
    let b = r.numbers("b", n, "NF", 0.0)?;
    let alpha = r.numbers("alpha", n, "NF", 0.0)?;
    let d = r.numbers("d", n, "NF", 0.0)?;
    let Slots { theta, r: rr, vars, constant_slot } = joint_slots(r, &sigma)?;
    for (s, _) in sigma.iter_mut().zip(&constant_slot).filter(|(_, c)| **c) {
        *s = 2;
    }
    Ok(Frames { ants, sigma, constant_slot, mu, gamma, b, alpha, d, theta, r: rr, vars })
}

/// `ant`, checked so that frames are numbered after their antecedent; a chain when absent.
fn antecedents(r: &mut Reader, n: usize) -> Result<Vec<usize>, ModelError> {
    let Some(e) = r.list("ant", n, "NF")?.cloned() else {
        r.absent.push("ant");
        return Ok((0..n).collect());
    };
    let mut v = Vec::with_capacity(n);
    for (i, it) in e.items.iter().enumerate() {
        let a = r.integer(&e.key, i + 1, it)?;
        if a < 0 || a > i as i64 {
            return Err(r.invalid(
                element(&e.key, i + 1),
                format!("antecedent {a} of frame {} is not a frame numbered before it", i + 1),
                format!("give a value in 0..={i} (0 = base): frames are numbered so that ant(j) < j"),
            ));
        }
        v.push(a as usize);
    }
    Ok(v)
}

/// `theta` and `r`: per frame, the joint slot (θ of a revolute, `r` of a prismatic joint) gives
/// the joint variable, the other one is a constant; both are constants for a fixed frame.
///
/// A joint slot that holds a constant (a number, or symbols given values by `--param`) fixes the
/// frame at that value, as SYMORO+ and openSYMORO mean it: their geometric model substitutes the
/// slot's content for the joint variable (`Robot.get_q` in `pysymoro/robot.py` returns `theta[j]`
/// or `r[j]` as the joint variable), so a number there is a constant angle or length (which
/// `Robot.get_angles`, the list of a frame's non-constant angles, leaves out). A warning says how
/// to write a moving joint with an offset instead (`th2 + 0.3`). A slot left out (no `theta` or `r`
/// key) is a moving joint, as openSYMORO's default table (`theta = th<j>`) has it.
fn joint_slots(r: &mut Reader, sigma: &[i64]) -> Result<Slots, ModelError> {
    let n = sigma.len();
    let theta_e = r.list("theta", n, "NF")?.cloned();
    let r_e = r.list("r", n, "NF")?.cloned();
    if theta_e.is_none() {
        r.absent.push("theta");
    }
    if r_e.is_none() {
        r.absent.push("r");
    }
    let constant_item = Item { val: Affine::constant(0.0), line: 0, text: "0".into(), params_used: Vec::new() };
    let mut theta = vec![0.0; n];
    let mut rr = vec![0.0; n];
    let mut vars: Vec<JointVar> = Vec::with_capacity(n);
    let mut constant_slot = vec![false; n];
    for j in 0..n {
        let th_item = theta_e.as_ref().map_or(&constant_item, |e| &e.items[j]);
        let r_item = r_e.as_ref().map_or(&constant_item, |e| &e.items[j]);
        let th_key = theta_e.as_ref().map_or("theta", |e| e.key.as_str()).to_string();
        let r_key = r_e.as_ref().map_or("r", |e| e.key.as_str()).to_string();
        let (slot_key, slot_item, given) = match sigma[j] {
            0 => {
                rr[j] = r.number(&r_key, j + 1, r_item);
                (th_key, th_item, theta_e.is_some())
            }
            1 => {
                theta[j] = r.number(&th_key, j + 1, th_item);
                (r_key, r_item, r_e.is_some())
            }
            _ => {
                theta[j] = r.number(&th_key, j + 1, th_item);
                rr[j] = r.number(&r_key, j + 1, r_item);
                vars.push(JointVar { offset: 0.0, symbol: None });
                continue;
            }
        };
        let var = joint_var(r.file, &slot_key, j + 1, slot_item)?;
        if var.symbol.is_some() || !given {
            vars.push(var);
            continue;
        }
        // A constant in the joint slot: the frame is fixed at that value.
        let (name, unit) = if sigma[j] == 0 { ("th", "θ") } else { ("r", "r") };
        let slot = if sigma[j] == 0 { &mut theta[j] } else { &mut rr[j] };
        *slot = var.offset;
        constant_slot[j] = true;
        let variable = format!("{name}{}", j + 1);
        let text = slot_item.text.trim();
        let moving = if var.offset == 0.0 && slot_item.params_used.is_empty() {
            variable
        } else if let Some(rest) = text.strip_prefix('-') {
            format!("{variable} - {}", rest.trim_start())
        } else {
            format!("{variable} + {text}")
        };
        let what = if slot_item.params_used.is_empty() {
            format!("`{text}` is a constant")
        } else {
            format!("`{text}` is a constant (--param {})", slot_item.params_used.join(", --param "))
        };
        r.warnings.push(Warning {
            element: element(&slot_key, j + 1),
            message: format!(
                "{what}, so frame {} is fixed at {unit} = {} (a constant in the joint variable's place, as SYMORO+ \
                 reads it); for a moving joint with that offset write `{moving}`",
                j + 1,
                var.offset
            ),
        });
        vars.push(JointVar { offset: 0.0, symbol: None });
    }
    Ok(Slots { theta, r: rr, vars, constant_slot })
}

/// `theta`, `r`, the joint variables and the frames fixed by a constant slot, as in [`Frames`].
struct Slots {
    theta: Vec<Real>,
    r: Vec<Real>,
    vars: Vec<JointVar>,
    constant_slot: Vec<bool>,
}

/// The joint slot's value: a constant offset plus at most the joint variable with coefficient ±1.
fn joint_var(file: &str, key: &str, index: usize, item: &Item) -> Result<JointVar, ModelError> {
    let v = &item.val;
    match v.terms.as_slice() {
        [] => Ok(JointVar { offset: v.c, symbol: None }),
        [(s, k)] if *k == 1.0 || *k == -1.0 => Ok(JointVar { offset: v.c, symbol: Some((s.clone(), *k)) }),
        [(s, k)] => Err(ModelError::invalid(
            file,
            element(key, index),
            format!("in `{}` the joint variable `{s}` has coefficient {k}; only 1 or -1 is supported", item.text),
            "write the joint variable alone plus a constant offset (e.g. th2 + pi/2); joint couplings are not supported",
        )),
        terms => {
            let names: Vec<String> = terms.iter().map(|t| format!("`{}`", t.0)).collect();
            // The joint variable is the symbol named after the frame (`th2`, `q3`, `r3`: its name
            // ends with the frame number) when exactly one is; the others need values.
            let numbered: Vec<usize> = (0..terms.len())
                .filter(|&i| {
                    let n = &terms[i].0;
                    n.strip_suffix(&index.to_string())
                        .is_some_and(|stem| !stem.is_empty() && !stem.ends_with(|c: char| c.is_ascii_digit()))
                })
                .collect();
            let fix = match numbered.as_slice() {
                [var] => {
                    let params: Vec<String> = (0..terms.len())
                        .filter(|i| i != var)
                        .map(|i| format!("--param {}=VALUE", terms[i].0))
                        .collect();
                    format!("`{}` is the joint variable; give the others values: {}", terms[*var].0, params.join(" "))
                }
                _ => "keep the joint variable symbolic and give every other symbol a value with --param NAME=VALUE"
                    .to_string(),
            };
            Err(ModelError::invalid(
                file,
                element(key, index),
                format!(
                    "`{}` has several symbols without a value ({}): only the joint variable may stay symbolic",
                    item.text,
                    names.join(", ")
                ),
                fix,
            ))
        }
    }
}

/// The inertial and drive columns of every link, and its external wrench.
pub(super) struct Inertial {
    /// `XX … M`, `IA FV FS` by key, one value per link (0 when the key is absent).
    columns: BTreeMap<&'static str, Vec<Real>>,
    /// Per link: the wrench `[CX CY CZ; FX FY FZ]` it exerts on the environment (frame `j`, moment
    /// about its origin), the entries without a value taken as 0.
    pub(super) wrenches: Vec<Force>,
    /// `KEY = text at index i` for every external force or moment entry that keeps a symbol
    /// without a value (openSYMORO writes `FX6 …` for the last link by default).
    pub(super) unknown_wrenches: Vec<String>,
    /// Per joint (`NJ` values): its stiffness `k` when `eta = 1` (a flexible joint).
    pub(super) flexible: Vec<Option<Real>>,
}

impl Inertial {
    /// The value of `key` for link `j + 1`.
    pub(super) fn col(&self, key: &str, j: usize) -> Real {
        self.columns.get(key).map_or(0.0, |v| v[j])
    }
}

fn inertial(r: &mut Reader, n: usize, nj: usize) -> Result<Inertial, ModelError> {
    let mut columns: BTreeMap<&str, Vec<Real>> = BTreeMap::new();
    for key in INERTIA_KEYS.iter().chain(&DRIVE_KEYS) {
        let v = r.numbers(key, n, "NL", 0.0)?;
        columns.insert(*key, v);
    }
    let mut wrenches = vec![Force::zero(); n];
    let mut unknown_wrenches = Vec::new();
    for (k, key) in WRENCH_KEYS.iter().enumerate() {
        let Some(e) = r.list(key, n, "NL")? else { continue };
        for (i, it) in e.items.iter().enumerate() {
            if !it.val.is_constant() {
                unknown_wrenches.push(format!("{} = {} at index {}", e.key, it.text, i + 1));
                continue;
            }
            // FX FY FZ are the force, CX CY CZ the moment.
            match k {
                0..=2 => wrenches[i].lin[k] = it.val.c,
                _ => wrenches[i].ang[k - 3] = it.val.c,
            }
        }
    }
    for key in JOINT_KEYS {
        r.list(key, nj, "NJ")?;
    }
    let flexible = flexibility(r, nj)?;
    Ok(Inertial { columns, wrenches, unknown_wrenches, flexible })
}

/// `eta` and `k` (openSYMORO's flexible joints, `NJ` values each): `eta_j` is 0 or 1, and a
/// flexible joint needs a stiffness `k_j > 0`; absent keys mean rigid joints (no warning: older
/// files do not write them).
fn flexibility(r: &mut Reader, nj: usize) -> Result<Vec<Option<Real>>, ModelError> {
    let Some(eta) = r.list("eta", nj, "NJ")?.cloned() else {
        return Ok(vec![None; nj]);
    };
    let k = r.list("k", nj, "NJ")?.cloned();
    let mut out = Vec::with_capacity(nj);
    for (j, item) in eta.items.iter().enumerate() {
        match r.integer(&eta.key, j + 1, item)? {
            0 => out.push(None),
            1 => {
                let Some(k) = &k else {
                    return Err(r.invalid(
                        element(&eta.key, j + 1),
                        "the joint is flexible (eta = 1) but the file has no key k",
                        format!("give k = {{…}} with the stiffness of every flexible joint ({nj} values)"),
                    ));
                };
                let stiffness = r.number(&k.key, j + 1, &k.items[j]);
                if !(stiffness.is_finite() && stiffness > 0.0) {
                    return Err(r.invalid(
                        element(&k.key, j + 1),
                        format!("{stiffness} is not a stiffness of a flexible joint (eta = 1)"),
                        "give a finite stiffness > 0 (N·m/rad, or N/m for a prismatic joint)",
                    ));
                }
                out.push(Some(stiffness));
            }
            v => {
                return Err(r.invalid(
                    element(&eta.key, j + 1),
                    format!("{v} is not a flexibility flag"),
                    "use 0 (rigid) or 1 (flexible, with its stiffness in k)",
                ));
            }
        }
    }
    Ok(out)
}

/// The base keys that were given.
pub(super) struct BaseKeys {
    /// `W0 WP0 V0 VP0` (3 values each).
    pub(super) motion: Vec<(&'static str, Vec<Real>)>,
    /// `G`, the gravity acceleration in frame 0.
    pub(super) gravity: Option<Vec<Real>>,
    /// `Z`, the 4×4 transform world → frame 0, row by row.
    pub(super) z: Option<Vec<Real>>,
}

fn base(r: &mut Reader) -> Result<BaseKeys, ModelError> {
    let mut motion = Vec::new();
    for key in BASE_KEYS {
        if r.entries.contains_key(key) {
            let v = r.numbers(key, 3, ", {x, y, z}", 0.0)?;
            motion.push((key, v));
        }
    }
    let gravity = if r.entries.contains_key("G") { Some(r.numbers("G", 3, ", {GX, GY, GZ}", 0.0)?) } else { None };
    let z =
        if r.entries.contains_key("Z") { Some(r.numbers("Z", 16, ": the 4×4 matrix row by row", 0.0)?) } else { None };
    Ok(BaseKeys { motion, gravity, z })
}

/// Every symbol met outside a joint slot must have a value: a joint variable used elsewhere, or
/// symbols without a `--param`, are reported at their first use (all missing names together).
fn values_given(r: &mut Reader, vars: &[JointVar]) -> Result<(), ModelError> {
    let joint_symbols: BTreeMap<String, usize> =
        vars.iter().enumerate().filter_map(|(j, v)| v.symbol.as_ref().map(|s| (s.0.clone(), j + 1))).collect();
    r.missing.sort_by_key(|m| m.line);
    if let Some(m) = r.missing.iter().find(|m| joint_symbols.contains_key(&m.symbol)) {
        let frame = joint_symbols.get(&m.symbol).copied().unwrap_or(0);
        return Err(r.invalid(
            element(&m.key, m.index),
            format!(
                "`{}` is the joint variable of frame {frame}; a joint variable may appear only in its own joint's theta (revolute) or r (prismatic)",
                m.symbol
            ),
            "replace it by a number (or rename the parameter)",
        ));
    }
    let Some(first) = r.missing.first() else { return Ok(()) };
    let mut seen = BTreeSet::new();
    let names: Vec<&str> = r.missing.iter().map(|m| m.symbol.as_str()).filter(|s| seen.insert(*s)).collect();
    let problem = if names.len() == 1 {
        format!("symbol `{}` has no value", first.symbol)
    } else {
        let others: Vec<String> = r
            .missing
            .iter()
            .filter(|m| m.symbol != first.symbol)
            .map(|m| format!("`{}` (key {}, index {})", m.symbol, m.key, m.index))
            .collect();
        format!("symbol `{}` has no value (nor do {})", first.symbol, others.join(", "))
    };
    let fix = if names.len() <= 3 {
        let flags: Vec<String> = names.iter().map(|s| format!("--param {s}=VALUE")).collect();
        format!("give {} with {}", if names.len() == 1 { "it a value" } else { "them values" }, flags.join(" "))
    } else {
        format!(
            "give the {} symbols values in a parameter file, --param-file FILE with one `NAME = VALUE` line each (or \
             with --param NAME=VALUE)",
            names.len()
        )
    };
    Err(r.invalid(element(&first.key, first.index), problem, fix))
}
