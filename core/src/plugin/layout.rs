//! The plugin ABI's layout: a fingerprint of it ([`layout_hash`]), and the one-line cause of a
//! failed layout check ([`layout_mismatch`]).
//!
//! `abi_stable` checks every type that crosses the boundary; its report of a mismatch is long
//! (the layouts of both sides, a thousand lines and more) with the cause at its end. Here the
//! same check is run to get the structured errors, and the first is told in one line naming the
//! type and the field path to it. The fingerprint is what `percussim --version --verbose` shows
//! and what a message names when two builds say the same interface version but differ.

use std::collections::HashSet;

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
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    let mut seen = HashSet::new();
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        let key = format!(
            "{}::{}|{}|{}",
            l.mod_path(),
            l.full_type(),
            l.size(),
            l.alignment()
        );
        if !seen.insert(key.clone()) {
            continue;
        }
        h.write(&key);
        match l.data() {
            TLData::Primitive(p) => h.write(&format!("primitive {p:?}")),
            TLData::Opaque => h.write("opaque"),
            TLData::Struct { fields } => {
                h.write("struct");
                hash_fields(&mut h, fields);
            }
            TLData::Union { fields } => {
                h.write("union");
                hash_fields(&mut h, fields);
            }
            TLData::Enum(e) => {
                h.write("enum");
                h.write(e.variant_names.as_str());
                h.write(&format!("{:?}", e.field_count.as_slice()));
                hash_fields(&mut h, e.fields);
            }
            TLData::PrefixType(p) => {
                h.write(&format!("prefix {}", p.first_suffix_field));
                hash_fields(&mut h, p.fields);
            }
        }
        for layout in l.shared_vars().type_layouts().iter().rev() {
            stack.push(layout());
        }
    }
    h.0
}

fn hash_fields(h: &mut Fnv, fields: TLFields) {
    for f in fields.iter() {
        h.write(f.name());
        h.write(&f.layout().full_type().to_string());
        for func in f.function_range().iter() {
            h.write(&func.to_string());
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
    let path: Vec<String> = first
        .stack_trace
        .iter()
        .map(|step| match &step.expected {
            TLFieldOrFunction::Field(f) => f.name().to_string(),
            TLFieldOrFunction::Function(func) => format!("fn {}", func.name),
        })
        .collect();
    let ty = match first.stack_trace.last().map(|s| &s.expected) {
        Some(TLFieldOrFunction::Field(f)) => f.layout().full_type().to_string(),
        Some(TLFieldOrFunction::Function(func)) => format!("fn {}", func.name),
        None => errors.interface.full_type().to_string(),
    };
    if path.is_empty() {
        format!("{what} of type `{ty}`")
    } else {
        format!("{what} of type `{ty}` (at {})", path.join("."))
    }
}

/// One error in a few words, with the expected (this program's) and found (the plugin's) values.
fn describe(e: &AbiInstability) -> String {
    use AbiInstability as A;
    let pair = |what: &str, expected: String, found: String| {
        format!("{what}: {expected} here, {found} in the plugin")
    };
    match e {
        A::Size(v) => pair(
            "incompatible type size",
            v.expected.to_string(),
            v.found.to_string(),
        ),
        A::Alignment(v) => pair(
            "incompatible alignment",
            v.expected.to_string(),
            v.found.to_string(),
        ),
        A::FieldCountMismatch(v) => pair(
            "different number of fields",
            v.expected.to_string(),
            v.found.to_string(),
        ),
        A::Name(v) => pair(
            "different type",
            format!("`{}`", v.expected),
            format!("`{}`", v.found),
        ),
        A::UnexpectedField(v) => pair(
            "different field",
            format!("`{}`", v.expected.name()),
            format!("`{}`", v.found.name()),
        ),
        A::TooManyVariants(v) => pair(
            "different number of variants",
            v.expected.to_string(),
            v.found.to_string(),
        ),
        A::PackageVersion(v) => pair(
            "incompatible percussim-core versions",
            v.expected.version.to_string(),
            v.found.version.to_string(),
        ),
        other => {
            let text = format!("{other:?}");
            let mut short: String = text.chars().take(160).collect();
            if short.len() < text.len() {
                short.push('…');
            }
            format!("layouts differ: {short}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
