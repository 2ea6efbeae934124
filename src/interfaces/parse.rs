//! `.msg` and `.srv` text to the type descriptions of REP 2011, as rosidl reads them: the
//! `.msg` → IDL mapping of rosidl_adapter (`char` is `uint8`, `byte` is an octet, a bare
//! `Header` is `std_msgs/msg/Header`, a bare type name is the package's own message), constants
//! left out, an empty structure given rosidl's one `uint8` member, and a service expanded into
//! its service, request, response and event types (rosidl_generator_type_description's
//! `add_srv`).

use super::description::{Field, FieldType, IndividualTypeDescription};

/// What kind of interface file a text is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceKind {
    /// A message, `pkg/msg/Name.msg`.
    Msg,
    /// A service, `pkg/srv/Name.srv`: request, `---`, response.
    Srv,
}

impl InterfaceKind {
    /// The folder and the file extension: `msg` or `srv`.
    pub fn as_str(self) -> &'static str {
        match self {
            InterfaceKind::Msg => "msg",
            InterfaceKind::Srv => "srv",
        }
    }
}

/// A line of an interface file that does not read as a field, a constant or a comment.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{type_name}, line {line}: {reason}: `{text}`")]
pub struct ParseError {
    /// The interface, `pkg/msg/Name`.
    pub type_name: String,
    /// 1-based line number.
    pub line: usize,
    /// The line as written.
    pub text: String,
    /// What is wrong with it.
    pub reason: String,
}

// FieldType type ids (type_description_interfaces/msg/FieldType.msg).
const NESTED: u8 = 1;
const BOUNDED_STRING: u8 = 21;
const BOUNDED_WSTRING: u8 = 22;
const ARRAY: u8 = 48;
const BOUNDED_SEQUENCE: u8 = 96;
const UNBOUNDED_SEQUENCE: u8 = 144;

/// The type id of a primitive `.msg` type, `None` for a nested (message) type.
fn primitive_id(t: &str) -> Option<u8> {
    Some(match t {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

/// Parses `text`, the interface `pkg/kind/name`, into its individual type descriptions: one
/// for a message; the service, `_Request`, `_Response` and `_Event` for a service.
pub fn parse_interface(
    pkg: &str,
    kind: InterfaceKind,
    name: &str,
    text: &str,
) -> Result<Vec<IndividualTypeDescription>, ParseError> {
    let type_name = format!("{pkg}/{}/{name}", kind.as_str());
    match kind {
        InterfaceKind::Msg => Ok(vec![IndividualTypeDescription {
            fields: parse_fields(pkg, &type_name, text, 0)?,
            type_name,
        }]),
        InterfaceKind::Srv => {
            let lines: Vec<&str> = text.lines().collect();
            let split = lines
                .iter()
                .position(|l| l.trim() == "---")
                .ok_or_else(|| ParseError {
                    type_name: type_name.clone(),
                    line: lines.len(),
                    text: String::new(),
                    reason: "a service has no `---` between request and response".into(),
                })?;
            let request_text = lines[..split].join("\n");
            let response_text = lines[split + 1..].join("\n");
            let nested = |n: &str, id: u8, capacity: u64| FieldType {
                type_id: id,
                capacity,
                string_capacity: 0,
                nested_type_name: n.into(),
            };
            let field = |name: &str, t: FieldType| Field {
                name: name.into(),
                field_type: t,
                default_value: String::new(),
            };
            let (req, resp, event) = (
                format!("{type_name}_Request"),
                format!("{type_name}_Response"),
                format!("{type_name}_Event"),
            );
            Ok(vec![
                IndividualTypeDescription {
                    type_name: type_name.clone(),
                    fields: vec![
                        field("request_message", nested(&req, NESTED, 0)),
                        field("response_message", nested(&resp, NESTED, 0)),
                        field("event_message", nested(&event, NESTED, 0)),
                    ],
                },
                IndividualTypeDescription {
                    fields: parse_fields(pkg, &req, &request_text, 0)?,
                    type_name: req.clone(),
                },
                IndividualTypeDescription {
                    fields: parse_fields(pkg, &resp, &response_text, split + 1)?,
                    type_name: resp.clone(),
                },
                IndividualTypeDescription {
                    type_name: event,
                    fields: vec![
                        field(
                            "info",
                            nested("service_msgs/msg/ServiceEventInfo", NESTED, 0),
                        ),
                        field("request", nested(&req, NESTED + BOUNDED_SEQUENCE, 1)),
                        field("response", nested(&resp, NESTED + BOUNDED_SEQUENCE, 1)),
                    ],
                },
            ])
        }
    }
}

/// The fields of one structure; `first_line` is the 0-based line of `text` in its file.
fn parse_fields(
    pkg: &str,
    type_name: &str,
    text: &str,
    first_line: usize,
) -> Result<Vec<Field>, ParseError> {
    let mut fields = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = strip_comment(raw).trim();
        if line.is_empty() {
            continue;
        }
        let err = |reason: &str| ParseError {
            type_name: type_name.into(),
            line: first_line + i + 1,
            text: raw.trim().into(),
            reason: reason.into(),
        };
        let (type_token, rest) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| err("a field needs a type and a name"))?;
        let rest = rest.trim_start();
        let name_end = rest
            .find(|c: char| c.is_whitespace() || c == '=')
            .unwrap_or(rest.len());
        let (name, after) = rest.split_at(name_end);
        let after = after.trim();
        if after.starts_with('=') {
            continue; // a constant: not part of the type description
        }
        if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(err("the field name is not an identifier"));
        }
        let field_type = field_type(pkg, type_token).map_err(|r| err(&r))?;
        fields.push(Field {
            name: name.into(),
            default_value: default_text(field_type.type_id, after),
            field_type,
        });
    }
    if fields.is_empty() {
        fields.push(Field {
            name: "structure_needs_at_least_one_member".into(),
            field_type: FieldType {
                type_id: 3,
                capacity: 0,
                string_capacity: 0,
                nested_type_name: String::new(),
            },
            default_value: String::new(),
        });
    }
    Ok(fields)
}

/// The line up to a `#` that is not inside a quoted string.
fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return &line[..i],
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

/// A field's `.msg` type token (`float64`, `string<=8`, `pkg/Type[<=4]`) as a FieldType.
fn field_type(pkg: &str, token: &str) -> Result<FieldType, String> {
    let (base, offset, capacity) = match token.find('[') {
        None => (token, 0, 0),
        Some(open) => {
            let inner = token[open + 1..]
                .strip_suffix(']')
                .ok_or_else(|| format!("`{token}`: an array bound needs its `]`"))?;
            let bound = |s: &str| {
                s.parse::<u64>()
                    .map_err(|_| format!("`{token}`: `{s}` is not an array bound"))
            };
            let (offset, capacity) = if inner.is_empty() {
                (UNBOUNDED_SEQUENCE, 0)
            } else if let Some(n) = inner.strip_prefix("<=") {
                (BOUNDED_SEQUENCE, bound(n)?)
            } else {
                (ARRAY, bound(inner)?)
            };
            (&token[..open], offset, capacity)
        }
    };
    let (id, string_capacity, nested_type_name) = if let Some(n) = base.strip_prefix("string<=") {
        let n = n
            .parse::<u64>()
            .map_err(|_| format!("`{token}`: `{n}` is not a string bound"))?;
        (BOUNDED_STRING, n, String::new())
    } else if let Some(n) = base.strip_prefix("wstring<=") {
        let n = n
            .parse::<u64>()
            .map_err(|_| format!("`{token}`: `{n}` is not a string bound"))?;
        (BOUNDED_WSTRING, n, String::new())
    } else if let Some(id) = primitive_id(base) {
        (id, 0, String::new())
    } else {
        let nested = match base.split_once('/') {
            Some((p, t)) => format!("{p}/msg/{t}"),
            None if base == "Header" => "std_msgs/msg/Header".into(),
            None => format!("{pkg}/msg/{base}"),
        };
        if !nested
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/')
        {
            return Err(format!("`{token}` is not a type"));
        }
        (NESTED, 0, nested)
    };
    Ok(FieldType {
        type_id: id + offset,
        capacity,
        string_capacity,
        nested_type_name,
    })
}

/// A field's default value as rosidl_generator_type_description writes it (Python's `str` of
/// the value parsed as the field's type `type_id`: `True`, `0`, `1.0`); empty without one.
fn default_text(type_id: u8, text: &str) -> String {
    let float = matches!(type_id, 10 | 11);
    match text {
        "" => String::new(),
        t if t.eq_ignore_ascii_case("true") => "True".into(),
        t if t.eq_ignore_ascii_case("false") => "False".into(),
        t => match (t.parse::<i128>(), t.parse::<f64>()) {
            (Ok(i), _) if !float => i.to_string(),
            (_, Ok(x)) if float => format!("{x:?}"),
            _ => t.trim_matches(|c| c == '"' || c == '\'').into(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fields(text: &str) -> Vec<Field> {
        parse_interface("p", InterfaceKind::Msg, "T", text).unwrap()[0]
            .fields
            .clone()
    }

    #[test]
    fn types_bounds_and_arrays_map_as_rosidl_maps_them() {
        let f = fields(
            "char c\nbyte b\nstring<=8 s\nint32[3] a # three\nfloat64[<=4] q\nOther[] o\n\
             Header h\nstd_msgs/Empty e\nstring<=5[<=10] names\n",
        );
        let t: Vec<(u8, u64, u64, &str)> = f
            .iter()
            .map(|f| {
                let t = &f.field_type;
                (
                    t.type_id,
                    t.capacity,
                    t.string_capacity,
                    t.nested_type_name.as_str(),
                )
            })
            .collect();
        assert_eq!(
            t,
            [
                (3, 0, 0, ""),
                (16, 0, 0, ""),
                (21, 0, 8, ""),
                (6 + 48, 3, 0, ""),
                (11 + 96, 4, 0, ""),
                (1 + 144, 0, 0, "p/msg/Other"),
                (1, 0, 0, "std_msgs/msg/Header"),
                (1, 0, 0, "std_msgs/msg/Empty"),
                (21 + 96, 10, 5, ""),
            ]
        );
    }

    #[test]
    fn constants_and_comments_are_not_fields_and_defaults_read_as_python_prints_them() {
        let f = fields(
            "uint8 DEBUG=10 # a constant\nstring NAME = \"a # b\"\nbool on true\n\
             uint8 n 0\nfloat64 x 1\nstring label # no default\n",
        );
        let names: Vec<(&str, &str)> = f
            .iter()
            .map(|f| (f.name.as_str(), f.default_value.as_str()))
            .collect();
        assert_eq!(
            names,
            [("on", "True"), ("n", "0"), ("x", "1.0"), ("label", "")]
        );
    }

    #[test]
    fn an_empty_structure_gets_rosidls_placeholder_member() {
        let f = fields("# nothing\n\nuint8 ONLY_A_CONSTANT=1\n");
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].name, "structure_needs_at_least_one_member");
        assert_eq!(f[0].field_type.type_id, 3);
    }

    #[test]
    fn a_service_expands_into_service_request_response_and_event() {
        let d = parse_interface("p", InterfaceKind::Srv, "Do", "int32 a\n---\nbool ok\n").unwrap();
        let names: Vec<&str> = d.iter().map(|t| t.type_name.as_str()).collect();
        assert_eq!(
            names,
            [
                "p/srv/Do",
                "p/srv/Do_Request",
                "p/srv/Do_Response",
                "p/srv/Do_Event"
            ]
        );
        let event = &d[3].fields;
        assert_eq!(event[1].field_type.type_id, 97);
        assert_eq!(event[1].field_type.capacity, 1);
        assert_eq!(event[2].field_type.nested_type_name, "p/srv/Do_Response");
        let err = parse_interface("p", InterfaceKind::Srv, "Bad", "int32 a\n").unwrap_err();
        assert!(err.to_string().contains("p/srv/Bad"), "{err}");
    }

    #[test]
    fn a_line_that_is_not_a_field_names_the_interface_the_line_and_the_text() {
        let err =
            parse_interface("p", InterfaceKind::Msg, "T", "int32 a\nfloat64[x] b\n").unwrap_err();
        assert_eq!(err.line, 2);
        assert!(err.to_string().contains("p/msg/T, line 2"), "{err}");
        assert!(err.to_string().contains("float64[x] b"), "{err}");
        assert!(parse_interface("p", InterfaceKind::Msg, "T", "int32\n").is_err());
    }
}
