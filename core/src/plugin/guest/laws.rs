//! The guest side of structure laws: the plugin's own `inventory` law registrations behind the
//! ABI ([`super::law_abi`]), every call under `catch_unwind`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use abi_stable::sabi_trait::TD_Opaque;
use abi_stable::std_types::{RResult, RSliceMut, RString, RVec, Tuple2};

use abi_stable::std_types::RStr;

use crate::plugin::ffi::{panic_message, FfiParamSpec};
use crate::plugin::law_abi::*;
use crate::structure::law::{
    ContactLaw, GapParametriser, LawConstructor, LawKind, LawRegistration, LawSetup, WearHistory,
    WearLaw,
};

/// The law registrations linked into this plugin, sorted by type name (the `type_index` order).
fn registrations() -> &'static [&'static LawRegistration] {
    static LIST: OnceLock<Vec<&'static LawRegistration>> = OnceLock::new();
    LIST.get_or_init(|| {
        let mut list: Vec<_> = inventory::iter::<LawRegistration>
            .into_iter()
            .filter(|r| r.constructor.kind() == r.info.kind)
            .collect();
        list.sort_by_key(|r| r.info.type_name);
        list
    })
}

pub(super) extern "C" fn law_types() -> RVec<FfiLawInfo> {
    catch_unwind(|| {
        registrations()
            .iter()
            .map(|r| FfiLawInfo {
                type_name: RStr::from_str(r.info.type_name),
                kind: r.info.kind.into(),
                description: RStr::from_str(r.info.description),
                params: r.info.params.iter().map(FfiParamSpec::new).collect(),
            })
            .collect()
    })
    .unwrap_or_default()
}

/// Runs the constructor of `setup.type_index`, which must be of `kind`, under `catch_unwind`.
fn construct<T>(
    setup: &FfiLawSetup<'_>,
    kind: LawKind,
    make: impl FnOnce(&LawConstructor, &LawSetup<'_>) -> Option<Result<T, String>>,
) -> RResult<T, RString> {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let Some(reg) = registrations().get(setup.type_index) else {
            return Err(format!("no law type number {}", setup.type_index));
        };
        if setup.params.len() != reg.info.params.len() {
            return Err(format!(
                "the host passed {} parameters, the type declares {}",
                setup.params.len(),
                reg.info.params.len()
            ));
        }
        let law_setup = LawSetup {
            name: setup.name.as_str(),
            info: reg.info,
            params: setup.params.as_slice(),
        };
        make(&reg.constructor, &law_setup)
            .unwrap_or_else(|| Err(format!("'{}' is not a {kind}", reg.info.type_name)))
    }));
    match result {
        Ok(Ok(law)) => RResult::ROk(law),
        Ok(Err(message)) => RResult::RErr(RString::from(message)),
        Err(payload) => RResult::RErr(RString::from(format!(
            "panic while creating the {kind}: {}",
            panic_message(&*payload)
        ))),
    }
}

pub(super) extern "C" fn create_contact_law(
    setup: &FfiLawSetup<'_>,
) -> RResult<FfiContactLawBox, RString> {
    construct(setup, LawKind::Contact, |c, s| match c {
        LawConstructor::Contact(f) => {
            Some(f(s).map(|inner| FfiContactLaw_TO::from_value(WrappedLaw { inner }, TD_Opaque)))
        }
        _ => None,
    })
}

pub(super) extern "C" fn create_wear_law(
    setup: &FfiLawSetup<'_>,
) -> RResult<FfiWearLawBox, RString> {
    construct(setup, LawKind::Wear, |c, s| match c {
        LawConstructor::Wear(f) => {
            Some(f(s).map(|inner| FfiWearLaw_TO::from_value(WrappedLaw { inner }, TD_Opaque)))
        }
        _ => None,
    })
}

pub(super) extern "C" fn create_gap_parametriser(
    setup: &FfiLawSetup<'_>,
) -> RResult<FfiGapParametriserBox, RString> {
    construct(setup, LawKind::Gap, |c, s| match c {
        LawConstructor::Gap(f) => Some(
            f(s).map(|inner| FfiGapParametriser_TO::from_value(WrappedLaw { inner }, TD_Opaque)),
        ),
        _ => None,
    })
}

/// A law of the plugin behind the ABI.
struct WrappedLaw<L: ?Sized> {
    inner: Box<L>,
}

/// Runs a law call under `catch_unwind`; a returned error or a panic becomes an [`FfiLawError`].
#[inline(always)]
fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> RResult<T, FfiLawError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => RResult::ROk(v),
        Ok(Err(message)) => RResult::RErr(FfiLawError {
            panicked: false,
            message: message.into(),
        }),
        Err(payload) => RResult::RErr(FfiLawError {
            panicked: true,
            message: panic_message(&*payload).into(),
        }),
    }
}

fn ffi_parameters(list: impl FnOnce() -> Vec<(String, f64)>) -> FfiParameters {
    catch_unwind(AssertUnwindSafe(list))
        .unwrap_or_default()
        .into_iter()
        .map(|(name, value)| Tuple2(RString::from(name), value))
        .collect()
}

impl FfiContactLaw for WrappedLaw<dyn ContactLaw> {
    fn parameters(&self) -> FfiParameters {
        ffi_parameters(|| self.inner.parameters())
    }
    fn search_distance_m(&self) -> f64 {
        catch_unwind(AssertUnwindSafe(|| self.inner.search_distance_m())).unwrap_or(f64::NAN)
    }
    fn prescribed_pressure(&self) -> bool {
        catch_unwind(AssertUnwindSafe(|| self.inner.prescribed_pressure())).unwrap_or(false)
    }
    fn pressure(
        &self,
        batch: &FfiContactBatch<'_>,
        mut out: RSliceMut<'_, f64>,
    ) -> RResult<(), FfiLawError> {
        let b = batch.as_batch();
        guarded(|| self.inner.pressure(&b, out.as_mut_slice()))
    }
}

impl FfiWearLaw for WrappedLaw<dyn WearLaw> {
    fn parameters(&self) -> FfiParameters {
        ffi_parameters(|| self.inner.parameters())
    }
    fn history_variables(&self) -> RVec<FfiWearHistoryVariable> {
        catch_unwind(AssertUnwindSafe(|| self.inner.history_variables()))
            .unwrap_or_default()
            .iter()
            .map(FfiWearHistoryVariable::new)
            .collect()
    }
    fn wear_rate(
        &self,
        batch: &FfiWearBatch<'_>,
        mut history: RSliceMut<'_, f64>,
        mut out: RSliceMut<'_, f64>,
    ) -> RResult<(), FfiLawError> {
        let b = batch.as_batch();
        let mut h = WearHistory::new(history.as_mut_slice(), batch.history_count);
        guarded(|| self.inner.wear_rate(&b, &mut h, out.as_mut_slice()))
    }
}

impl FfiGapParametriser for WrappedLaw<dyn GapParametriser> {
    fn parameters(&self) -> FfiParameters {
        ffi_parameters(|| self.inner.parameters())
    }
    fn parametrise(
        &mut self,
        batch: &FfiGapBatch<'_>,
        mut out: RSliceMut<'_, f64>,
    ) -> RResult<bool, FfiLawError> {
        let b = batch.as_batch();
        let inner = &mut self.inner;
        guarded(|| inner.parametrise(&b, out.as_mut_slice()))
    }
}
