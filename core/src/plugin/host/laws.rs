//! The host side of structure laws in plugins: a law type of a loaded plugin, and host-side
//! handles that implement the SDK's law traits over the plugin objects.

use std::sync::Arc;

use abi_stable::std_types::{RResult, RSlice, RSliceMut, RStr};

use crate::network::ParamSpec;
use crate::plugin::abi::PluginRootRef;
use crate::plugin::ffi::FfiParamSpec;
use crate::plugin::law_abi::*;
use crate::registry::LawType;
use crate::structure::law::{
    ContactBatch, ContactLaw, GapBatch, GapParametriser, LawInfo, LawKind, LawSetup, ResolvedLaw,
    WearBatch, WearHistory, WearHistoryVariable, WearLaw,
};

/// One law type of a loaded plugin: what the registry's
/// [`crate::registry::LawFactory::Plugin`] calls.
pub struct PluginLawType {
    root: PluginRootRef,
    index: usize,
    /// The plugin file (for messages).
    pub file: Arc<str>,
    /// The type's metadata (converted once and leaked: the structure's law metadata is
    /// `'static`; its strings are the never-unloaded plugin's static data).
    pub info: &'static LawInfo,
}

impl std::fmt::Debug for PluginLawType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginLawType")
            .field("file", &self.file)
            .field("type_name", &self.info.type_name)
            .finish()
    }
}

impl PluginLawType {
    pub(super) fn new(root: PluginRootRef, index: usize, file: Arc<str>, ffi: &FfiLawInfo) -> Self {
        let params: Vec<ParamSpec> = ffi.params.iter().map(FfiParamSpec::to_spec).collect();
        let info = Box::leak(Box::new(LawInfo {
            type_name: ffi.type_name.as_str(),
            kind: ffi.kind.into(),
            description: ffi.description.as_str(),
            params: params.leak(),
        }));
        PluginLawType {
            root,
            index,
            file,
            info,
        }
    }
}

impl LawType for PluginLawType {
    /// Creates an instance in the plugin.
    fn create(&self, setup: &LawSetup<'_>) -> Result<ResolvedLaw, String> {
        let ffi = FfiLawSetup {
            type_index: self.index,
            name: RStr::from_str(setup.name),
            params: RSlice::from_slice(setup.params),
        };
        let handle = |parameters| PluginLaw {
            file: self.file.clone(),
            type_name: self.info.type_name,
            parameters,
        };
        let result = match self.info.kind {
            LawKind::Contact => {
                (self.root.create_contact_law())(&ffi)
                    .into_result()
                    .map(|object| {
                        let parameters = report(object.parameters());
                        ResolvedLaw::Contact(Box::new(PluginContactLaw {
                            search_distance_m: object.search_distance_m(),
                            prescribed_pressure: object.prescribed_pressure(),
                            object,
                            law: handle(parameters),
                        }))
                    })
            }
            LawKind::Wear => (self.root.create_wear_law())(&ffi)
                .into_result()
                .map(|object| {
                    let parameters = report(object.parameters());
                    let history = object
                        .history_variables()
                        .iter()
                        .map(FfiWearHistoryVariable::to_variable)
                        .collect();
                    ResolvedLaw::Wear(Box::new(PluginWearLaw {
                        object,
                        law: handle(parameters),
                        history,
                    }))
                }),
            LawKind::Gap => (self.root.create_gap_parametriser())(&ffi)
                .into_result()
                .map(|object| {
                    let parameters = report(object.parameters());
                    ResolvedLaw::Gap(Box::new(PluginGapParametriser {
                        object,
                        law: handle(parameters),
                    }))
                }),
        };
        result.map_err(|m| m.into_string())
    }
}

fn report(list: FfiParameters) -> Vec<(String, f64)> {
    list.into_iter().map(|t| (t.0.into_string(), t.1)).collect()
}

/// What every host-side law handle knows about its plugin law.
struct PluginLaw {
    file: Arc<str>,
    type_name: &'static str,
    /// The law's parameter report, read once at creation.
    parameters: Vec<(String, f64)>,
}

impl PluginLaw {
    /// The SDK error of a failed plugin call (allocates only on failure).
    #[cold]
    fn error(&self, e: FfiLawError) -> String {
        if e.panicked {
            format!("panic in plugin {}: {}", self.file, e.message)
        } else {
            e.message.into_string()
        }
    }

    #[inline]
    fn check<T>(&self, r: RResult<T, FfiLawError>) -> Result<T, String> {
        match r {
            RResult::ROk(v) => Ok(v),
            RResult::RErr(e) => Err(self.error(e)),
        }
    }
}

struct PluginContactLaw {
    object: FfiContactLawBox,
    law: PluginLaw,
    search_distance_m: f64,
    prescribed_pressure: bool,
}

impl ContactLaw for PluginContactLaw {
    fn name(&self) -> &str {
        self.law.type_name
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        self.law.parameters.clone()
    }
    fn search_distance_m(&self) -> f64 {
        self.search_distance_m
    }
    fn prescribed_pressure(&self) -> bool {
        self.prescribed_pressure
    }
    fn pressure(&self, batch: &ContactBatch<'_>, out: &mut [f64]) -> Result<(), String> {
        let b = FfiContactBatch::new(batch);
        self.law
            .check(self.object.pressure(&b, RSliceMut::from_mut_slice(out)))
    }
}

struct PluginWearLaw {
    object: FfiWearLawBox,
    law: PluginLaw,
    /// The law's history variables, read once at creation.
    history: Vec<WearHistoryVariable>,
}

impl WearLaw for PluginWearLaw {
    fn name(&self) -> &str {
        self.law.type_name
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        self.law.parameters.clone()
    }
    fn history_variables(&self) -> Vec<WearHistoryVariable> {
        self.history.clone()
    }
    fn wear_rate(
        &self,
        batch: &WearBatch<'_>,
        history: &mut WearHistory<'_>,
        out: &mut [f64],
    ) -> Result<(), String> {
        let b = FfiWearBatch::new(batch, history.count());
        self.law.check(self.object.wear_rate(
            &b,
            RSliceMut::from_mut_slice(history.as_mut_slice()),
            RSliceMut::from_mut_slice(out),
        ))
    }
}

struct PluginGapParametriser {
    object: FfiGapParametriserBox,
    law: PluginLaw,
}

impl GapParametriser for PluginGapParametriser {
    fn name(&self) -> &str {
        self.law.type_name
    }
    fn parameters(&self) -> Vec<(String, f64)> {
        self.law.parameters.clone()
    }
    fn parametrise(&mut self, batch: &GapBatch<'_>, out: &mut [f64]) -> Result<bool, String> {
        let b = FfiGapBatch::new(batch);
        let r = self.object.parametrise(&b, RSliceMut::from_mut_slice(out));
        self.law.check(r)
    }
}
