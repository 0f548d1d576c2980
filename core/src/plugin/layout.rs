//! The plugin ABI's layout: a fingerprint of it ([`layout_hash`]), and the one-line cause of a
//! failed layout check ([`layout_mismatch`]).
//!
//! `abi_stable` checks every type that crosses the boundary; its report of a mismatch is long
//! (the layouts of both sides, a thousand lines and more) with the cause at its end. Here the
//! same check is run to get the structured errors, and the first is told in one line naming the
//! type and the field path to it. The fingerprint is what `percussim --version --verbose` shows
//! and what a message names when two builds say the same interface version but differ.

use std::collections::{HashMap, HashSet};

use abi_stable::abi_stability::abi_checking::{
    check_layout_compatibility, AbiInstability, AbiInstabilityErrors,
};
use abi_stable::type_layout::{TLData, TLFieldOrFunction, TLFields, TypeLayout};
use abi_stable::StableAbi;

use super::abi::PluginRootRef;

/// FNV-1a, 64 bit: a fixed, dependency-free hash (the same in every build).
struct Fnv(u64);

impl Fnv {
    fn write(&mut self, text: &str) {
        for b in text.bytes().chain(std::iter::once(0xff)) {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// The layout fingerprint of this build's plugin ABI (the root module and every type it
/// reaches).
pub fn layout_hash() -> u64 {
    hash_of(<PluginRootRef as StableAbi>::LAYOUT)
}

/// `0x` and 16 hex digits.
pub fn hash_text(hash: u64) -> String {
    format!("{hash:#018x}")
}

/// The fingerprint of a layout and every type it reaches: per type its module path, full name,
/// size, alignment, kind, field names and types, and function signatures — what `abi_stable`
/// compares — but not the crate versions or source positions, so a change of documentation or
/// of an unrelated item leaves it as it is.
pub fn hash_of(root: &'static TypeLayout) -> u64 {
    let mut memo = HashMap::new();
    let mut active = HashSet::new();
    node_hash(root, &mut memo, &mut active)
}

/// The address of a layout: the identity of a node of the type graph within one walk (the same
/// type may have several copies of its layout in a binary; they hash alike).
fn address(l: &'static TypeLayout) -> usize {
    l as *const TypeLayout as usize
}

/// The name of a type and what identifies it beyond the name: its size and alignment.
fn type_text(l: &'static TypeLayout) -> String {
    format!(
        "{}::{}|{}|{}",
        l.mod_path(),
        l.full_type(),
        l.size(),
        l.alignment()
    )
}

/// The types a layout refers to directly: its fields' types, the parameter and return types of
/// the function pointers among them, and its shared type layouts (generic parameters and what
/// its fields' functions use), in declaration order.
fn children(l: &'static TypeLayout, text: &mut dyn FnMut(&str)) -> Vec<&'static TypeLayout> {
    let mut next = Vec::new();
    let mut fields = |kind: &str, fields: TLFields, text: &mut dyn FnMut(&str)| {
        text(kind);
        for f in fields.iter() {
            text(f.name());
            next.push(f.layout());
            for func in f.function_range().iter() {
                text(&func.to_string());
                next.extend(func.param_type_layouts.iter().map(|l| l()));
                next.extend(func.return_type_layout().map(|l| l()));
            }
        }
    };
    match l.data() {
        TLData::Primitive(p) => text(&format!("primitive {p:?}")),
        TLData::Opaque => text("opaque"),
        TLData::Struct { fields: f } => fields("struct", f, text),
        TLData::Union { fields: f } => fields("union", f, text),
        TLData::Enum(e) => {
            text(e.variant_names.as_str());
            text(&format!("{:?}", e.field_count.as_slice()));
            fields("enum", e.fields, text);
        }
        TLData::PrefixType(p) => {
            fields(&format!("prefix {}", p.first_suffix_field), p.fields, text)
        }
    }
    next.extend(l.shared_vars().type_layouts().iter().map(|l| l()));
    next
}

/// The structural hash of a layout: its own description and the hashes of the types it refers
/// to (a type met again while its own hash is being taken counts by its name only).
fn node_hash(
    l: &'static TypeLayout,
    memo: &mut HashMap<usize, u64>,
    active: &mut HashSet<usize>,
) -> u64 {
    let at = address(l);
    if let Some(h) = memo.get(&at) {
        return *h;
    }
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    h.write(&type_text(l));
    if !active.insert(at) {
        return h.0;
    }
    for child in children(l, &mut |t| h.write(t)) {
        let c = node_hash(child, memo, active);
        h.write(&format!("{c:x}"));
    }
    active.remove(&at);
    memo.insert(at, h.0);
    h.0
}

/// Visits `root` and every type it reaches, once each, giving `visit` each one's name.
#[cfg(test)]
fn walk(root: &'static TypeLayout, visit: &mut dyn FnMut(&str)) {
    let mut seen = HashSet::new();
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        if seen.insert(address(l)) {
            visit(&type_text(l));
            stack.extend(children(l, &mut |_| {}));
        }
    }
}

/// Why the layout of a plugin's root module does not match this program's, in one line, or
/// `None` when it does match (or the plugin has no layout to compare).
pub fn layout_mismatch(plugin: Option<&'static TypeLayout>) -> Option<String> {
    let plugin = plugin?;
    let errors = check_layout_compatibility(<PluginRootRef as StableAbi>::LAYOUT, plugin).err()?;
    Some(first_cause(&errors))
}

/// The first error of a layout check: what differs, in which type, reached through which fields.
fn first_cause(errors: &AbiInstabilityErrors) -> String {
    let Some(first) = errors.errors.iter().find(|e| !e.errs.is_empty()) else {
        return "the layouts differ".to_string();
    };
    let what = first
        .errs
        .first()
        .map(describe)
        .unwrap_or_else(|| "the layouts differ".to_string());
    // The named fields on the way (not tuple positions, parameters, return values or the
    // trait objects' inner fields).
    let mut path: Vec<String> = Vec::new();
    for step in first.stack_trace.iter() {
        let TLFieldOrFunction::Field(f) = &step.expected else {
            continue;
        };
        let name = f.name();
        let inner = name.chars().all(|c| c.is_ascii_digit())
            || name.starts_with("field_")
            || name.starts_with("param_")
            || matches!(name, "__returns" | "obj" | "vtable" | "_self");
        if !inner && path.last().map(String::as_str) != Some(name) {
            path.push(name.to_string());
        }
    }
    let ty = match first.stack_trace.last().map(|s| &s.expected) {
        Some(TLFieldOrFunction::Field(f)) => f.layout().full_type().to_string(),
        Some(TLFieldOrFunction::Function(func)) => format!("fn {}", func.name),
        None => errors.interface.full_type().to_string(),
    };
    if path.is_empty() {
        format!("type `{ty}` differs: {what}")
    } else {
        format!("type `{ty}` (in {}) differs: {what}", path.join(" → "))
    }
}

/// One error in a few words, with the expected (this program's) and found (the plugin's) values.
fn describe(e: &AbiInstability) -> String {
    use AbiInstability as A;
    let pair = |what: &str, expected: String, found: String| {
        format!("{what} {expected} here, {found} in the plugin")
    };
    match e {
        A::Size(v) => pair("size", format!("{} bytes", v.expected), v.found.to_string()),
        A::Alignment(v) => pair("alignment", v.expected.to_string(), v.found.to_string()),
        A::FieldCountMismatch(v) => pair("fields:", v.expected.to_string(), v.found.to_string()),
        A::Name(v) => pair(
            "type",
            format!("`{}`", v.expected),
            format!("`{}`", v.found),
        ),
        A::UnexpectedField(v) => pair(
            "field",
            format!("`{}`", v.expected.name()),
            format!("`{}`", v.found.name()),
        ),
        A::TooManyVariants(v) => pair("variants:", v.expected.to_string(), v.found.to_string()),
        A::PackageVersion(v) => pair(
            "percussim-core",
            v.expected.version.to_string(),
            v.found.version.to_string(),
        ),
        other => {
            let text = format!("{other:?}");
            let mut short: String = text.chars().take(160).collect();
            if short.len() < text.len() {
                short.push('…');
            }
            format!("the layouts differ: {short}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_walk_reaches_the_types_inside_the_laws_vtables() {
        let mut keys = Vec::new();
        walk(<PluginRootRef as StableAbi>::LAYOUT, &mut |t| {
            keys.push(t.to_string())
        });
        for ty in [
            "FfiWearBatch",
            "FfiWearHistoryVariable",
            "FfiContactBatch",
            "FfiStepContext",
        ] {
            assert!(keys.iter().any(|k| k.contains(ty)), "{ty} not reached");
        }
    }

    #[test]
    fn the_fingerprint_is_fixed_and_tells_types_apart() {
        assert_eq!(layout_hash(), layout_hash());
        let a = hash_of(<super::super::law_abi::FfiWearBatch<'static> as StableAbi>::LAYOUT);
        let b = hash_of(<super::super::law_abi::FfiGapBatch<'static> as StableAbi>::LAYOUT);
        assert_ne!(a, b);
        assert_eq!(hash_text(0xab), "0x00000000000000ab");
    }

    #[test]
    fn the_same_layout_matches_and_another_is_told_in_one_line() {
        assert_eq!(
            layout_mismatch(Some(<PluginRootRef as StableAbi>::LAYOUT)),
            None
        );
        let other = <super::super::law_abi::FfiGapBatch<'static> as StableAbi>::LAYOUT;
        let cause = layout_mismatch(Some(other)).expect("a mismatch");
        assert!(!cause.contains('\n'), "{cause}");
        assert!(cause.len() < 300, "{cause}");
    }
}
