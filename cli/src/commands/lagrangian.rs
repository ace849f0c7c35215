//! `resgen eval` on a Lagrangian model file (`kind = "lagrangian"`, format in
//! `docs/formats/lagrangian.md`): the model is read ([`resgen_runtime::parse::lagrangian`]), its
//! dynamics derived symbolically ([`resgen_codegen::model::lagrangian`]) and evaluated from the
//! derived expression graph at every state of the samples file. DH tables are `.toml` too: the
//! top-level `kind` key tells them apart.

use std::path::Path;

use resgen_codegen::model::lagrangian::derive_lagrangian;
use resgen_runtime::eval::Samples;
use resgen_runtime::input;
use resgen_runtime::parse::lagrangian::{self, LagrangianModel};
use resgen_runtime::spatial::Real;

use super::eval::{Backend, EvalArgs};
use crate::error::Error;

/// Whether `path` is a `.toml` file that declares `kind = "lagrangian"`. A file that cannot be
/// read is not one (the robot loader then reports why it cannot be read).
pub fn is_lagrangian(path: &Path) -> bool {
    let toml = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    toml && input::read_text(path, input::Kind::Robot).is_ok_and(|text| lagrangian::declares_lagrangian(&text))
}

/// One state's values (the keys of a rigid robot's report).
#[allow(non_snake_case)]
struct Sample {
    q: Vec<Real>,
    qd: Vec<Real>,
    qdd: Vec<Real>,
    M: Vec<Vec<Real>>,
    C: Vec<Vec<Real>>,
    c: Vec<Real>,
    g: Vec<Real>,
    tau: Vec<Real>,
    kinetic_energy: Real,
    potential_energy: Real,
}

impl Sample {
    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "q": self.q, "qd": self.qd, "qdd": self.qdd, "M": self.M, "C": self.C, "c": self.c, "g": self.g,
            "tau": self.tau, "kinetic_energy": self.kinetic_energy, "potential_energy": self.potential_energy,
        })
    }

    /// The first entry that is not finite (`M[1][0]`, `kinetic_energy`).
    fn first_non_finite(&self) -> Option<String> {
        let vector = |name: &str, v: &[Real]| v.iter().position(|x| !x.is_finite()).map(|k| format!("{name}[{k}]"));
        let matrix = |name: &str, m: &[Vec<Real>]| {
            m.iter().enumerate().find_map(|(i, row)| vector(&format!("{name}[{i}]"), row))
        };
        matrix("M", &self.M)
            .or_else(|| matrix("C", &self.C))
            .or_else(|| vector("c", &self.c))
            .or_else(|| vector("g", &self.g))
            .or_else(|| vector("tau", &self.tau))
            .or_else(|| (!self.kinetic_energy.is_finite()).then(|| "kinetic_energy".to_string()))
            .or_else(|| (!self.potential_energy.is_finite()).then(|| "potential_energy".to_string()))
    }
}

/// Why an option of `resgen eval` does not apply to a Lagrangian model.
fn refuse(option: &'static str, why: &'static str) -> Error {
    Error::LagrangianUnsupported { command: "eval", option, why }
}

/// `resgen eval MODEL.toml --samples S.json` for a Lagrangian model: one line of JSON with `M`,
/// `C` (Christoffel form), `c = C q̇`, `g`, `tau`, `kinetic_energy`, `potential_energy` per state.
///
/// # Errors
/// The options that do not apply (`--backend generated`, `--elastic`, `--params`, `--lock`,
/// `--param`, `--param-file`, `--assembly`), the model file's errors, expressions the derivation
/// does not support or a kinetic energy that is not quadratic in the velocities, the samples
/// file's errors (lengths against the number of coordinates, non-finite values), and non-finite
/// results.
pub fn eval_json(args: &EvalArgs) -> Result<String, Error> {
    let robot = &args.robot;
    for (given, option, why) in [
        (
            args.backend == Backend::Generated,
            "--backend generated",
            "a Lagrangian model is evaluated from its derived expression graph; generated crates are for robot descriptions so far: drop the option",
        ),
        (
            args.elastic.elastic.is_some(),
            "--elastic",
            "elastic joints belong to robot descriptions: write the elasticity into the model's energies",
        ),
        (args.params.path().is_some(), "--params", "identified models are of robot descriptions: drop the option"),
        (
            !robot.locks.is_empty(),
            "--lock",
            "a Lagrangian model has no joints to lock: write the fixed coordinate as a parameter",
        ),
        (
            !robot.params.is_empty() || robot.param_file.is_some(),
            "--param",
            "a Lagrangian model's parameters are its [parameters] table: edit the values there",
        ),
        (!robot.assembly.is_empty(), "--assembly", "a Lagrangian model has no closed loops: drop the option"),
    ] {
        if given {
            return Err(refuse(option, why));
        }
    }
    let model = lagrangian::read(&robot.robot)?;
    let mut unused: Vec<&str> = Vec::new();
    if model.stiffness.is_some() {
        unused.push("[stiffness] (K q)");
    }
    if model.damping.is_some() {
        unused.push("[damping] (D q̇)");
    }
    if model.input.is_some() {
        unused.push("[input] (G u)");
    }
    if !model.outputs.is_empty() {
        unused.push("[outputs] (h(q))");
    }
    if !unused.is_empty() {
        eprintln!(
            "warning: {}: {} are read and checked but not part of eval's report, which holds the Lagrangian's terms \
             (tau = M q̈ + C q̇ + g with g = ∂U/∂q)",
            robot.robot.display(),
            unused.join(", ")
        );
    }
    let derivation = derive_lagrangian(&model)?;
    let samples = read_samples(&model, &args.samples)?;
    let file = args.samples.display().to_string();
    let mut out = Vec::with_capacity(samples.samples.len());
    for (i, s) in samples.samples.into_iter().enumerate() {
        let v = derivation.evaluate(&s.q, &s.qd, &s.qdd);
        let sample = Sample {
            q: s.q,
            qd: s.qd,
            qdd: s.qdd,
            M: v.M,
            C: v.C,
            c: v.c,
            g: v.g,
            tau: v.tau,
            kinetic_energy: v.kinetic_energy,
            potential_energy: v.potential_energy,
        };
        if let Some(what) = sample.first_non_finite() {
            return Err(Error::NotFinite { file, sample: i, what });
        }
        out.push(sample.to_json());
    }
    // `backend` is `lagrangian`: the values come from the derived expression graph.
    let report = serde_json::json!({
        "name": model.name, "backend": "lagrangian", "dof": model.dof(), "coordinates": model.coordinates,
        "samples": out,
    });
    let mut json =
        serde_json::to_string(&report).map_err(|source| Error::Serialize { what: "serialize the report", source })?;
    json.push('\n');
    Ok(json)
}

/// Reads the samples file and checks every vector: one finite value per coordinate.
fn read_samples(model: &LagrangianModel, path: &Path) -> Result<Samples, Error> {
    let label = format!("{} (Lagrangian model: its coordinates)", model.name);
    crate::commands::eval::read_samples_of(&label, &model.coordinates, path)
}
