//! The first URDF pass, over the XML with [`roxmltree`]: a well-formed document with a `<robot>`
//! root and no xacro macros, the structure of every `<link>` and `<joint>` and every number resgen
//! reads (with the line of the element at fault), and what `urdf-rs` hides: whether `<inertial>`,
//! `<axis>` and `<limit>` are present and which `<limit>` attributes are given.

use roxmltree::{Document, Node, ParsingOptions};

use super::xml::{Allowed, Ctx};
use crate::ModelError;

/// What the XML pass learned about one `<link>`.
pub(super) struct LinkOutline {
    /// Line of the `<link>` tag.
    pub(super) line: u32,
    /// An `<inertial>` is written.
    pub(super) inertial: bool,
}

/// Which `<limit>` attributes are written.
pub(super) struct LimitOutline {
    pub(super) effort: bool,
    pub(super) velocity: bool,
}

/// What the XML pass learned about one `<joint>`.
pub(super) struct JointOutline {
    /// Line of the `<joint>` tag.
    pub(super) line: u32,
    /// An `<axis>` is written.
    pub(super) axis: bool,
    /// The `<limit>`, if written.
    pub(super) limit: Option<LimitOutline>,
}

/// Result of the XML pass: the top-level links and joints in document order.
pub(super) struct Outline {
    pub(super) links: Vec<LinkOutline>,
    pub(super) joints: Vec<JointOutline>,
}

const JOINT_TYPES: &str = "revolute, continuous, prismatic or fixed";

/// Deepest element nesting accepted (`<robot>` is level 1). A URDF is 4 to 5 levels deep
/// (`<robot><link><collision><geometry><box>`); the limit keeps `urdf-rs`, whose conversion is
/// recursive, from overflowing the stack on absurdly nested input.
pub const MAX_DEPTH: usize = 64;

impl Outline {
    /// Checks `text` (without its byte-order mark) and outlines its links and joints.
    ///
    /// # Errors
    /// [`ModelError::Syntax`] for an empty file or XML that is not well-formed;
    /// [`ModelError::Invalid`] for elements nested deeper than [`MAX_DEPTH`], a root other than
    /// `<robot>`, xacro macros, and any element or number [`Ctx::link`] or [`Ctx::joint`] rejects.
    pub(super) fn read(text: &str, file: &str) -> Result<Outline, ModelError> {
        if text.trim().is_empty() {
            return Err(ModelError::Syntax {
                file: file.into(),
                message: "the file is empty; a URDF file holds one <robot> element".into(),
            });
        }
        let options = ParsingOptions { allow_dtd: true, ..ParsingOptions::default() };
        let doc = Document::parse_with_options(text, options).map_err(|e| {
            let pos = e.pos();
            if matches!(&e, roxmltree::Error::UnknownNamespace(prefix, _) if prefix == "xacro") {
                return xacro(file, &format!("<xacro:...> (line {})", pos.row));
            }
            let mut message = format!("not well-formed XML: {e}");
            if !message.contains(&pos.to_string()) {
                message.push_str(&format!(" (at line {}, column {})", pos.row, pos.col));
            }
            ModelError::Syntax { file: file.into(), message }
        })?;
        let cx = Ctx { file, doc: &doc };
        cx.depth()?;
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(ModelError::invalid(
                file,
                format!("<{}> (line {})", root.tag_name().name(), cx.line(root)),
                format!("the root element is <{}>, not <robot>: this is not a URDF file", root.tag_name().name()),
                "give a URDF file (its root element is <robot name=\"...\">)",
            ));
        }
        if let Some(x) = root.descendants().find(|n| {
            n.is_element()
                && (n.tag_name().namespace().is_some_and(|ns| ns.contains("xacro"))
                    || n.tag_name().name().starts_with("xacro:"))
        }) {
            return Err(xacro(file, &format!("<{}> (line {})", x.tag_name().name(), cx.line(x))));
        }
        let mut links = Vec::new();
        let mut joints = Vec::new();
        for n in root.children().filter(Node::is_element) {
            match n.tag_name().name() {
                "link" => links.push(cx.link(n, links.len())?),
                "joint" => joints.push(cx.joint(n, joints.len())?),
                "material" => cx.material("robot", n)?,
                _ => {}
            }
        }
        Ok(Outline { links, joints })
    }
}

impl Ctx<'_, '_> {
    /// The elements are nested at most [`MAX_DEPTH`] deep, found without recursion (as roxmltree
    /// parses): nodes come in document order, each after its parent.
    fn depth(&self) -> Result<(), ModelError> {
        let mut depths: Vec<usize> = Vec::new();
        for n in self.doc.descendants() {
            let parent = n.parent().map_or(0, |p| depths.get(p.id().get_usize()).copied().unwrap_or(0));
            let depth = parent + usize::from(n.is_element());
            let id = n.id().get_usize();
            if depths.len() <= id {
                depths.resize(id + 1, 0);
            }
            depths[id] = depth;
            if depth > MAX_DEPTH {
                return Err(self.invalid(
                    format!("<{}> (line {})", n.tag_name().name(), self.line(n)),
                    format!("elements are nested more than {MAX_DEPTH} levels deep"),
                    "a URDF is 4 to 5 levels deep (<robot><link><collision><geometry><box>): check that every element is closed",
                ));
            }
        }
        Ok(())
    }

    /// An optional `<origin xyz rpy>`.
    fn origin(&self, owner: &str, n: Node) -> Result<(), ModelError> {
        if let Some(o) = self.single(owner, n, "origin")? {
            self.vector(owner, o, "xyz", Allowed::Finite)?;
            self.vector(owner, o, "rpy", Allowed::Finite)?;
        }
        Ok(())
    }

    /// Checks the `k`-th `<link>` (0-based, for messages when it has no name).
    fn link(&self, n: Node, k: usize) -> Result<LinkOutline, ModelError> {
        let line = self.line(n);
        let Some(name) = n.attribute("name") else {
            return Err(self.invalid(
                format!("link #{} (line {line})", k + 1),
                "has no name attribute",
                "give every link a unique name=\"...\"",
            ));
        };
        let owner = format!("link \"{name}\"");
        let inertial = self.single(&owner, n, "inertial")?;
        if let Some(i) = inertial {
            let owner = format!("{owner} <inertial>");
            self.origin(&owner, i)?;
            let m = self.required(&owner, i, "mass", "<mass value=\"...\"/> (kg)")?;
            self.required_scalar(&owner, m, "value", Allowed::Finite)?;
            let t = self.required(
                &owner,
                i,
                "inertia",
                "<inertia ixx=\"..\" ixy=\"..\" ixz=\"..\" iyy=\"..\" iyz=\"..\" izz=\"..\"/> (kg·m², about the centre of mass)",
            )?;
            for a in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                self.required_scalar(&owner, t, a, Allowed::Finite)?;
            }
        }
        for c in n.children().filter(|c| c.is_element() && matches!(c.tag_name().name(), "collision" | "visual")) {
            let owner = format!("{owner} <{}>", c.tag_name().name());
            self.origin(&owner, c)?;
            let g =
                self.required(&owner, c, "geometry", "<geometry> with one <box>, <cylinder>, <sphere> or <mesh>")?;
            self.geometry(&owner, g)?;
            if let Some(m) = self.single(&owner, c, "material")? {
                self.material(&owner, m)?;
            }
        }
        Ok(LinkOutline { line, inertial: inertial.is_some() })
    }

    /// A `<material>` (in a `<visual>` or at the top level): `urdf-rs` requires its name, and the
    /// `rgba` of its `<color>`.
    fn material(&self, owner: &str, m: Node) -> Result<(), ModelError> {
        self.attr(owner, m, "name", "material name")?;
        let owner = format!("{owner} <material>");
        if let Some(c) = self.single(&owner, m, "color")? {
            self.attr(&owner, c, "rgba", "0.5 0.5 0.5 1")?;
            self.numbers(&owner, c, "rgba", Allowed::Finite, 4)?;
        }
        if let Some(t) = self.single(&owner, m, "texture")? {
            self.attr(&owner, t, "filename", "texture file")?;
        }
        Ok(())
    }

    /// A `<geometry>` with exactly one shape, whose sizes are finite and ≥ 0.
    fn geometry(&self, owner: &str, g: Node) -> Result<(), ModelError> {
        if let Some(t) = g.children().find(|c| c.is_text() && c.text().is_some_and(|t| !t.trim().is_empty())) {
            return Err(self.invalid(
                self.at(owner, g),
                format!("unexpected text \"{}\"", t.text().unwrap_or_default().trim()),
                "a <geometry> holds only its shape element",
            ));
        }
        let shapes: Vec<Node> = g.children().filter(Node::is_element).collect();
        let fix = "give exactly one <box size>, <cylinder radius length>, <capsule radius length>, <sphere radius> or <mesh filename>";
        let [s] = shapes.as_slice() else {
            return Err(self.invalid(
                self.at(owner, g),
                format!("has {} shape elements, expected one", shapes.len()),
                fix,
            ));
        };
        let s = *s;
        match s.tag_name().name() {
            "box" => {
                self.attr(owner, s, "size", "0.1 0.1 0.1")?;
                self.vector(owner, s, "size", Allowed::NonNegative)?;
            }
            "cylinder" | "capsule" => {
                self.required_scalar(owner, s, "radius", Allowed::NonNegative)?;
                self.required_scalar(owner, s, "length", Allowed::NonNegative)?;
            }
            "sphere" => {
                self.required_scalar(owner, s, "radius", Allowed::NonNegative)?;
            }
            "mesh" => {
                self.attr(owner, s, "filename", "package://...")?;
                self.vector(owner, s, "scale", Allowed::Finite)?;
            }
            other => {
                return Err(self.invalid(self.at(owner, s), format!("unknown geometry <{other}>"), fix));
            }
        }
        Ok(())
    }

    /// Checks the `k`-th `<joint>` (0-based): type, parent and child, origin, axis, limit, and the
    /// optional elements urdf-rs reads.
    fn joint(&self, n: Node, k: usize) -> Result<JointOutline, ModelError> {
        let line = self.line(n);
        let Some(name) = n.attribute("name") else {
            return Err(self.invalid(
                format!("joint #{} (line {line})", k + 1),
                "has no name attribute",
                "give every joint a unique name=\"...\"",
            ));
        };
        let owner = format!("joint \"{name}\"");
        let element = format!("{owner} (line {line})");
        let Some(kind) = n.attribute("type") else {
            return Err(self.invalid(element, "has no type attribute", format!("add type=\"...\": {JOINT_TYPES}")));
        };
        for tag in ["parent", "child"] {
            let p = self.required(&owner, n, tag, &format!("<{tag} link=\"...\"/>"))?;
            self.attr(&owner, p, "link", "link name")?;
        }
        match kind {
            "revolute" | "continuous" | "prismatic" | "fixed" => {}
            "floating" | "planar" | "spherical" => {
                let child =
                    self.single(&owner, n, "child")?.and_then(|c| c.attribute("link")).unwrap_or_default().to_string();
                return Err(unsupported_type(self.file, &element, kind, &child));
            }
            other => {
                return Err(self.invalid(
                    element,
                    format!("unknown joint type \"{other}\""),
                    format!("use one of {JOINT_TYPES}"),
                ));
            }
        }
        self.origin(&owner, n)?;
        let axis = self.single(&owner, n, "axis")?;
        if let Some(a) = axis {
            self.attr(&owner, a, "xyz", "0 0 1")?;
            self.vector(&owner, a, "xyz", Allowed::Finite)?;
        }
        let limit = match self.single(&owner, n, "limit")? {
            Some(l) => {
                self.scalar(&owner, l, "lower", Allowed::NotNan)?;
                self.scalar(&owner, l, "upper", Allowed::NotNan)?;
                let effort = self.scalar(&owner, l, "effort", Allowed::NotNegative)?.is_some();
                let velocity = self.scalar(&owner, l, "velocity", Allowed::NotNegative)?.is_some();
                if !velocity && !self.version_1_2() {
                    return Err(self.invalid(
                        self.at(&owner, l),
                        "has no velocity attribute (required before URDF 1.2)",
                        "add velocity=\"...\" (rad/s or m/s)",
                    ));
                }
                Some(LimitOutline { effort, velocity })
            }
            None => None,
        };
        if let Some(d) = self.single(&owner, n, "dynamics")? {
            self.scalar(&owner, d, "damping", Allowed::Finite)?;
            self.scalar(&owner, d, "friction", Allowed::Finite)?;
        }
        if let Some(m) = self.single(&owner, n, "mimic")? {
            self.attr(&owner, m, "joint", "joint name")?;
            self.scalar(&owner, m, "multiplier", Allowed::Finite)?;
            self.scalar(&owner, m, "offset", Allowed::Finite)?;
        }
        if let Some(c) = self.single(&owner, n, "calibration")? {
            for a in ["rising", "falling"] {
                self.scalar(&owner, c, a, Allowed::Any)?;
            }
        }
        if let Some(c) = self.single(&owner, n, "safety_controller")? {
            self.attr(&owner, c, "k_velocity", "10")?;
            for a in ["soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"] {
                self.scalar(&owner, c, a, Allowed::Any)?;
            }
        }
        Ok(JointOutline { line, axis: axis.is_some(), limit })
    }

    /// The URDF version is at least 1.2 (read as `urdf-rs` does: `major.minor`, else 1.0).
    fn version_1_2(&self) -> bool {
        self.doc
            .root_element()
            .attribute("version")
            .and_then(|v| {
                let (major, minor) = v.trim().split_once('.')?;
                Some((major.parse::<u32>().ok()?, minor.parse::<u32>().ok()?))
            })
            .is_some_and(|v| v >= (1, 2))
    }
}

/// A `floating`, `planar` or `spherical` joint: what it is and how to describe the robot instead.
pub(super) fn unsupported_type(file: &str, element: &str, kind: &str, child: &str) -> ModelError {
    let kind = kind.to_ascii_lowercase();
    let dof = match kind.as_str() {
        "floating" => "a 6-DoF",
        "planar" => "a 3-DoF (planar)",
        _ => "a 3-DoF (ball)",
    };
    ModelError::invalid(
        file,
        element,
        format!(
            "type \"{kind}\" is {dof} joint; resgen models fixed-base robots whose joints are revolute, continuous, prismatic or fixed"
        ),
        format!(
            "make it type=\"fixed\"; if it only attaches the robot to the world, remove it and its parent link so that its child link \"{child}\" becomes the root{}",
            if kind == "floating" { "" } else { " (or replace it by a chain of 1-DoF joints through massless links)" }
        ),
    )
}

/// The file still holds xacro macros.
fn xacro(file: &str, element: &str) -> ModelError {
    ModelError::invalid(
        file,
        element,
        "the file uses xacro macros, which resgen does not expand",
        "expand it first: xacro robot.urdf.xacro > robot.urdf",
    )
}
