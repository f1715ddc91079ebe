//! The controllers of a comparison as the command line names them: a registered name
//! (`pid`), or an external program with its label (`external:se3=controllers/examples/se3.py`).

use crate::scenario::Override;

/// Longest label, characters (a folder name and a table cell).
const MAX_LABEL_CHARS: usize = 40;

/// One controller of a comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    /// The label of its row, figures and folder; `None` for a plain `external`, which takes the
    /// child's `ready.name` once started.
    pub label: Option<String>,
    /// The registry name (`controller.kind`).
    pub kind: String,
    /// The program of `external:LABEL=COMMAND`, as `controller.external.command`.
    pub command: Option<Vec<String>>,
}

impl ControllerSpec {
    /// Parses `NAME` or `external:LABEL=COMMAND`. COMMAND is split at spaces; when its first word
    /// ends in `.py` it runs under `python3`. The reason on failure.
    pub fn parse(arg: &str) -> Result<Self, String> {
        let arg = arg.trim();
        let Some(rest) = arg.strip_prefix("external:") else {
            if arg.is_empty() {
                return Err("an empty controller name".into());
            }
            return Ok(Self {
                label: (arg != quadsim_controllers::external::NAME).then(|| arg.to_string()),
                kind: arg.to_string(),
                command: None,
            });
        };
        let (label, command) = rest.split_once('=').ok_or_else(|| {
            format!("`{arg}`: an external controller is `external:LABEL=COMMAND`, e.g. `external:se3=py/se3.py`")
        })?;
        check_label(label).map_err(|r| format!("`{arg}`: {r}"))?;
        let mut words: Vec<String> = command.split_whitespace().map(str::to_string).collect();
        if words.is_empty() {
            return Err(format!("`{arg}`: no command after `=`"));
        }
        if words[0].ends_with(".py") {
            words.insert(0, "python3".into());
        }
        Ok(Self {
            label: Some(label.to_string()),
            kind: quadsim_controllers::external::NAME.to_string(),
            command: Some(words),
        })
    }

    /// The scenario overrides that select this controller.
    pub fn overrides(&self) -> Result<Vec<Override>, crate::ScenarioError> {
        let mut o = vec![format!("controller.kind={}", self.kind).parse()?];
        if let Some(cmd) = &self.command {
            let array = toml::Value::Array(cmd.iter().cloned().map(toml::Value::String).collect());
            o.push(format!("controller.external.command={array}").parse()?);
        }
        Ok(o)
    }
}

/// A label is 1 to 40 ASCII letters, digits, `.`, `-` or `_`, not starting with `.`: it names a
/// folder.
fn check_label(label: &str) -> Result<(), String> {
    let ok = !label.is_empty()
        && label.chars().count() <= MAX_LABEL_CHARS
        && !label.starts_with('.')
        && label
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "the label `{label}` must be 1 to {MAX_LABEL_CHARS} letters, digits, '.', '-' or '_', not starting \
             with '.' (it names a folder)"
        ))
    }
}

/// Makes `labels` distinct by appending `-2`, `-3`, ... to repeats, in order.
pub fn distinct(labels: &mut [String]) {
    for i in 1..labels.len() {
        if labels[..i].contains(&labels[i]) {
            let base = labels[i].clone();
            let mut k = 2;
            while labels[..i].contains(&format!("{base}-{k}")) {
                k += 1;
            }
            labels[i] = format!("{base}-{k}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_external_programs_parse() {
        let pid = ControllerSpec::parse("pid").expect("pid");
        assert_eq!(
            (pid.label.as_deref(), pid.kind.as_str(), pid.command),
            (Some("pid"), "pid", None)
        );
        let ext = ControllerSpec::parse("external").expect("external");
        assert_eq!((ext.label, ext.kind.as_str()), (None, "external"));
        let se3 = ControllerSpec::parse("external:se3=controllers/examples/se3.py").expect("se3");
        assert_eq!(se3.label.as_deref(), Some("se3"));
        assert_eq!(
            se3.command.as_deref(),
            Some(&["python3".to_string(), "controllers/examples/se3.py".to_string()][..])
        );
        let o = se3.overrides().expect("overrides");
        assert_eq!(o[1].key, ["controller", "external", "command"]);
        let bin = ControllerSpec::parse("external:c=./ctrl --gain 2").expect("binary");
        assert_eq!(bin.command.expect("command"), ["./ctrl", "--gain", "2"]);
    }

    #[test]
    fn bad_specs_say_why() {
        for (arg, says) in [
            ("external:se3", "external:LABEL=COMMAND"),
            ("external:=a.py", "the label ``"),
            ("external:a/b=a.py", "names a folder"),
            ("external:.x=a.py", "names a folder"),
            ("external:se3=", "no command"),
            ("", "empty"),
        ] {
            let err = ControllerSpec::parse(arg).expect_err(arg);
            assert!(err.contains(says), "{arg}: {err}");
        }
    }

    #[test]
    fn repeated_labels_get_a_suffix() {
        let mut l = vec!["a".to_string(), "b".into(), "a".into(), "a".into(), "a-2".into()];
        distinct(&mut l);
        assert_eq!(l, ["a", "b", "a-2", "a-3", "a-2-2"]);
    }
}
