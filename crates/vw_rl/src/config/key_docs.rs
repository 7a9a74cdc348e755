//! `vw train config`: every key of a learner's defaults under the first sentence of its
//! doc comment, read at run time from the config structs (`documented`'s
//! `DocumentedFields`, which also refuses at compile time a field without a doc).

use documented::DocumentedFields;
use toml::{Table, Value};
use vw_env::{EnvConfig, RewardConfig, RewardShaping, TaskConfig, TerrainChoice};
use vw_policy::Learner;
use vw_sim::{ControllerConfig, FaultConfig, SimConfig, SpeedPidConfig, TerrainColliderConfig};
use vw_terrain::{CropConfig, Curriculum, OffMap};

use super::toml_file::{LEARNER_KEY, table_of};
use super::{CurriculumConfig, PpoConfig, TrainConfig, ValidationConfig, WarmStartConfig};
use crate::error::{Result, RlError};
use crate::experimental::{AdaptiveCurriculum, ExperimentalConfig};

/// The docs of the struct (or enum) one table of the config is, and its field names
/// (none for an enum, whose names are variants, not keys).
struct Fields {
    names: &'static [&'static str],
    doc: fn(&str) -> Option<&'static str>,
}

/// An enum's variant docs (its table's keys are not its field names).
fn variants<T: DocumentedFields>() -> Fields {
    Fields {
        names: &[],
        ..fields::<T>()
    }
}

fn fields<T: DocumentedFields>() -> Fields {
    fn doc<T: DocumentedFields>(key: &str) -> Option<&'static str> {
        // Variants are named in Rust's case, keys in snake case (`height` is `Height`).
        T::get_field_docs(key)
            .or_else(|_| T::get_field_docs(pascal(key)))
            .ok()
    }
    Fields {
        names: T::FIELD_NAMES,
        doc: doc::<T>,
    }
}

/// The type of the table at `path` (dotted; "" is the top).
fn table_fields(path: &str) -> Option<Fields> {
    Some(match path {
        "" => fields::<TrainConfig>(),
        "env" => fields::<EnvConfig>(),
        "env.curriculum" => fields::<Curriculum>(),
        "env.terrain" => variants::<TerrainChoice>(),
        "env.task" => fields::<TaskConfig>(),
        "env.reward" => fields::<RewardConfig>(),
        "env.crop" => fields::<CropConfig>(),
        "env.crop.off_map" => variants::<OffMap>(),
        "env.sim" => fields::<SimConfig>(),
        "env.sim.terrain" => fields::<TerrainColliderConfig>(),
        "env.sim.controller" => fields::<ControllerConfig>(),
        "env.sim.controller.speed" => fields::<SpeedPidConfig>(),
        "env.sim.fault" => fields::<FaultConfig>(),
        "ppo" => fields::<PpoConfig>(),
        "curriculum" => fields::<CurriculumConfig>(),
        "warm_start" => fields::<WarmStartConfig>(),
        "validation" => fields::<ValidationConfig>(),
        "experimental" => fields::<ExperimentalConfig>(),
        "experimental.reward" => fields::<RewardShaping>(),
        "experimental.adaptive_curriculum" => fields::<AdaptiveCurriculum>(),
        _ => return None,
    })
}

/// The doc of `key` = `value` in the table at `path`. A tagged enum's `kind` is the
/// doc of the variant it names.
fn key_doc(path: &str, key: &str, value: &Value) -> Option<&'static str> {
    let fields = table_fields(path)?;
    match (path, key, value) {
        ("env.terrain", "kind", Value::String(variant)) => (fields.doc)(variant),
        _ => (fields.doc)(key),
    }
}

/// Every key of `learner`'s defaults as TOML, each under the first sentence of its doc;
/// keys the defaults leave unset are listed as comments. It reads back as those defaults.
pub fn documented_defaults(learner: Learner) -> Result<String> {
    let defaults = table_of(&TrainConfig::for_learner(learner))?;
    let mut out = format!(
        "# Every key of the `{}` learner's defaults, under the first sentence of its doc.\n\
         # A run config names its learner and sets only what it changes.\n\n\
         # The learner whose defaults a run config starts from: rl or rl_residual.\n\
         {LEARNER_KEY} = \"{}\"\n",
        learner.name(),
        learner.name()
    );
    write_table(&mut out, "", &defaults)?;
    Ok(out)
}

fn write_table(out: &mut String, path: &str, table: &Table) -> Result<()> {
    let dotted = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    let doc = |k: &str, v: &Value| {
        key_doc(path, k, v).ok_or_else(|| no_doc(format!("`{}` has no doc", dotted(k))))
    };
    for (k, v) in table.iter().filter(|(_, v)| !v.is_table()) {
        out.push_str(&format!("# {}\n{k} = {v}\n", one_line(doc(k, v)?)));
    }
    if let Some(fields) = table_fields(path) {
        for k in fields
            .names
            .iter()
            .copied()
            .filter(|k| !table.contains_key(*k))
        {
            let text =
                (fields.doc)(k).ok_or_else(|| no_doc(format!("`{}` has no doc", dotted(k))))?;
            out.push_str(&format!("# {}\n# {k}: unset\n", one_line(text)));
        }
    }
    for (k, v) in table.iter() {
        if let Value::Table(sub) = v {
            out.push_str(&format!("\n# {}\n[{}]\n", one_line(doc(k, v)?), dotted(k)));
            write_table(out, &dotted(k), sub)?;
        }
    }
    Ok(())
}

/// The first sentence of a doc comment, on one line: up to the first full stop followed
/// by a capital (so "i.e. with" and "1.3 m" do not end it).
pub fn one_line(doc: &str) -> String {
    let flat = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    let end = flat
        .match_indices(". ")
        .find(|(i, _)| flat[i + 2..].starts_with(|c: char| c.is_uppercase()))
        .map_or(flat.len(), |(i, _)| i + 1);
    flat[..end].to_string()
}

/// `snake_case` as `PascalCase`.
fn pascal(key: &str) -> String {
    key.split('_')
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_uppercase().chain(c).collect::<String>())
                .unwrap_or_default()
        })
        .collect()
}

fn no_doc(message: String) -> RlError {
    RlError::ConfigWrite(message)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn the_documented_defaults_read_back_as_the_defaults_and_every_key_has_its_doc() {
        for learner in Learner::ALL {
            let text = documented_defaults(learner).unwrap();
            let back = TrainConfig::from_toml(&text, "documented defaults").unwrap();
            assert_eq!(back, TrainConfig::for_learner(learner), "{text}");
            assert!(
                text.contains("# Adam learning rate at the start.\nlearning_rate = 0.0003\n"),
                "{text}"
            );
            assert!(
                text.contains("\n# encoder: unset\n"),
                "an unset option is listed: {text}"
            );
            assert!(text.contains("\n[env.sim.controller.speed]\n"), "{text}");
        }
        let text = documented_defaults(Learner::RlResidual).unwrap();
        assert!(text.contains("learner = \"rl_residual\"\n"), "{text}");
        assert!(text.contains("speed_output = \"symmetric\"\n"), "{text}");
    }

    #[test]
    fn one_line_is_the_first_sentence() {
        assert_eq!(
            one_line("Adam epsilon. Default 1e-5\n(cleanrl)."),
            "Adam epsilon."
        );
        assert_eq!(
            one_line("Measured on the training\n episodes, i.e. with noise. Default 1."),
            "Measured on the training episodes, i.e. with noise."
        );
        assert_eq!(one_line("A course 1.3 m wide"), "A course 1.3 m wide");
        assert_eq!(pascal("height"), "Height");
        assert_eq!(pascal("scan_patches"), "ScanPatches");
    }
}
