//! The node's six `rcl_interfaces` parameter services, served here instead of by ros2-client
//! (whose `describe_parameters` knows no descriptions, ranges or read-only parameters): on
//! `<fqn>/list_parameters`, `get_parameters`, `get_parameter_types`, `set_parameters`,
//! `set_parameters_atomically` and `describe_parameters`, with the descriptors of
//! [`crate::config::node_params`].
//!
//! The values stay in ros2-client's store (the node is made with
//! `NodeOptions::start_parameter_services(false)`): a set goes through `Node::set_parameter`,
//! which runs the node's validator and set action and publishes `/parameter_events`. Before that,
//! [`answer`] refuses what the store would not know to refuse: a read-only parameter, a change of
//! type, a value outside its range — checked with [`NodeSettings::apply_param`] on a copy of the
//! settings in force, the same check the validator makes, so a set of several parameters at once
//! (`set_parameters_atomically`) is all or nothing.
//!
//! The `Node` is neither `Send` nor `Sync` and lives in the event loop: each service is a local
//! task that forwards its requests to the loop as a [`ParamRequest`] with a oneshot for the
//! answer, and the loop calls [`answer`] (as `serve_trigger` does for the calibration services).

use crate::host::dds::{from_ros, to_ros};
use ros2_client::parameters::{
    raw, NumericRange, Parameter, ParameterDescriptor, ParameterType, ParameterValue,
};
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Message, Node, ServiceTypeName};
use tokio::sync::{mpsc, oneshot};

use crate::config::node::NodeSettings;
use crate::config::node_params::{self, ParamRange};
use crate::host::service::forward_service;
use crate::ros_args::ParamValue;

/// The parameter ros2-client's store keeps itself: it runs no validator or set action for it, so
/// the event loop hears of a change only from [`answer`]'s return value.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// A call of one of the parameter services on its way to the event loop, with the way back.
pub enum ParamRequest {
    List(
        ListParametersRequest,
        oneshot::Sender<ListParametersResponse>,
    ),
    Get(GetParametersRequest, oneshot::Sender<GetParametersResponse>),
    Types(
        GetParameterTypesRequest,
        oneshot::Sender<GetParameterTypesResponse>,
    ),
    Set(SetParametersRequest, oneshot::Sender<SetParametersResponse>),
    SetAtomically(
        SetParametersRequest,
        oneshot::Sender<SetParametersAtomicallyResponse>,
    ),
    Describe(
        DescribeParametersRequest,
        oneshot::Sender<DescribeParametersResponse>,
    ),
}

/// Serves the six services under `fqn` (the node's fully qualified name) on `node`: each request
/// goes to the event loop through `tx` as `wrap(request)`; the loop answers with [`answer`].
pub fn serve_parameters<E: Send + 'static>(
    node: &mut Node,
    fqn: &str,
    tx: mpsc::UnboundedSender<E>,
    wrap: fn(ParamRequest) -> E,
) -> Result<(), String> {
    let t = tx;
    serve(
        node,
        fqn,
        "list_parameters",
        "ListParameters",
        t.clone(),
        wrap,
        ParamRequest::List,
    )?;
    serve(
        node,
        fqn,
        "get_parameters",
        "GetParameters",
        t.clone(),
        wrap,
        ParamRequest::Get,
    )?;
    serve(
        node,
        fqn,
        "get_parameter_types",
        "GetParameterTypes",
        t.clone(),
        wrap,
        ParamRequest::Types,
    )?;
    serve(
        node,
        fqn,
        "set_parameters",
        "SetParameters",
        t.clone(),
        wrap,
        ParamRequest::Set,
    )?;
    serve(
        node,
        fqn,
        "set_parameters_atomically",
        "SetParametersAtomically",
        t.clone(),
        wrap,
        ParamRequest::SetAtomically,
    )?;
    serve(
        node,
        fqn,
        "describe_parameters",
        "DescribeParameters",
        t,
        wrap,
        ParamRequest::Describe,
    )
}

/// One service: `rcl_interfaces/<ty>` on `<fqn>/<service>`, its requests forwarded as
/// `wrap(make(request, reply))`. A request whose reply is dropped (the node stopping) gets none.
fn serve<Req, Resp, E>(
    node: &mut Node,
    fqn: &str,
    service: &str,
    ty: &str,
    tx: mpsc::UnboundedSender<E>,
    wrap: fn(ParamRequest) -> E,
    make: fn(Req, oneshot::Sender<Resp>) -> ParamRequest,
) -> Result<(), String>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
    E: Send + 'static,
{
    forward_service(
        node,
        &format!("{}/{service}", fqn.trim_end_matches('/')),
        ServiceTypeName::new("rcl_interfaces", ty),
        tx,
        move |req, reply| wrap(make(req, reply)),
        None,
    )
    .map(drop)
}

/// Answers `req` from the node's parameters, `settings` being the settings in force (the event
/// loop's). Returns the parameters it changed whose change no set action announced (only
/// [`USE_SIM_TIME`]): the event loop applies those as it does the set action's.
pub fn answer(
    node: &Node,
    settings: &NodeSettings,
    req: ParamRequest,
) -> Vec<(String, ParamValue)> {
    let mut unannounced = Vec::new();
    match req {
        ParamRequest::List(r, reply) => {
            let names = node.list_parameters();
            let (names, prefixes) =
                node_params::list(names.iter().map(String::as_str), &r.prefixes, r.depth);
            let result = ListParametersResult { names, prefixes };
            let _ = reply.send(ListParametersResponse { result });
        }
        ParamRequest::Get(r, reply) => {
            let values = r.names.iter().map(|n| value(node, n).into()).collect();
            let _ = reply.send(GetParametersResponse { values });
        }
        ParamRequest::Types(r, reply) => {
            let values = r
                .names
                .iter()
                .map(|n| ParameterValue::to_parameter_type_raw(&value(node, n)))
                .collect();
            let _ = reply.send(GetParameterTypesResponse { values });
        }
        ParamRequest::Describe(r, reply) => {
            // As rclcpp: a name the node does not declare empties the whole answer (its
            // ParameterNotDeclaredException, which its parameter service catches).
            let values = if r.names.iter().all(|n| node.get_parameter(n).is_some()) {
                r.names.iter().map(|n| descriptor(node, n).into()).collect()
            } else {
                Vec::new()
            };
            let _ = reply.send(DescribeParametersResponse { values });
        }
        ParamRequest::Set(r, reply) => {
            // One by one, as rclcpp: each sees the ones before it that were accepted.
            let mut next = settings.clone();
            let results = r
                .parameter
                .into_iter()
                .map(Parameter::from)
                .map(|p| {
                    let mut trial = next.clone();
                    let done =
                        admit(node, &mut trial, &p).and_then(|v| set(node, p, v, &mut unannounced));
                    if done.is_ok() {
                        next = trial;
                    }
                    raw::SetParametersResult::from(done)
                })
                .collect();
            let _ = reply.send(SetParametersResponse { results });
        }
        ParamRequest::SetAtomically(r, reply) => {
            // All are checked, in order and together, before any is set.
            let params: Vec<Parameter> = r.parameter.into_iter().map(Parameter::from).collect();
            let mut trial = settings.clone();
            let done = params
                .iter()
                .map(|p| admit(node, &mut trial, p))
                .collect::<Result<Vec<_>, _>>()
                .and_then(|values| {
                    params
                        .into_iter()
                        .zip(values)
                        .try_for_each(|(p, v)| set(node, p, v, &mut unannounced))
                });
            let result = raw::SetParametersResult::from(done);
            let _ = reply.send(SetParametersAtomicallyResponse { result });
        }
    }
    unannounced
}

/// The value of `name`, `NotSet` for a name the node does not have.
fn value(node: &Node, name: &str) -> ParameterValue {
    node.get_parameter(name).unwrap_or(ParameterValue::NotSet)
}

/// The descriptor of `name`: ours, typed from the current value; ros2-client's for a parameter
/// we do not describe, and its "unknown parameter" (type NOT_SET) for one the node lacks (not
/// answered: a request that names one gets no descriptors).
fn descriptor(node: &Node, name: &str) -> ParameterDescriptor {
    let Some(v) = node.get_parameter(name) else {
        return ParameterDescriptor::unknown(name);
    };
    let Some(d) = node_params::describe(name) else {
        return ParameterDescriptor::from_value(name, &v);
    };
    ParameterDescriptor {
        name: d.name,
        param_type: v.to_parameter_type(),
        description: d.description,
        additional_constraints: d.additional_constraints,
        read_only: d.read_only,
        dynamic_typing: false,
        range: match d.range {
            ParamRange::None => NumericRange::NotSpecified,
            ParamRange::Float { from, to, step } => NumericRange::FloatingPointRange {
                from_value: from,
                to_value: to,
                step,
            },
            ParamRange::Integer { from, to, step } => NumericRange::IntegerRange {
                from_value: from,
                to_value: to,
                step,
            },
        },
    }
}

/// Checks one parameter of a set request against the node and applies it to `settings` (a copy:
/// the trial of the request). The reasons name the parameter and the value.
fn admit(node: &Node, settings: &mut NodeSettings, p: &Parameter) -> Result<ParamValue, String> {
    let name = p.name.as_str();
    let current = node
        .get_parameter(name)
        .ok_or_else(|| format!("parameter {name} is not declared by this node"))?;
    if node_params::is_read_only(name) {
        return Err(format!(
            "parameter {name} is read-only: it takes effect at start-up (set it with \
             --ros-args -p, a parameter file or the config file)"
        ));
    }
    let (now, asked) = (current.to_parameter_type(), p.value.to_parameter_type());
    if asked == ParameterType::NotSet {
        return Err(format!(
            "parameter {name} cannot be unset (it is a statically typed {})",
            type_name(now)
        ));
    }
    let v = from_ros(&p.value).ok_or_else(|| {
        format!(
            "parameter {name}: a {} value is not supported here",
            type_name(asked)
        )
    })?;
    // The same rules as for `-p` and parameter files (`NodeSettings::apply_param`): an integer
    // for a double, and a bool for `calibration.commissioning` (YAML reads `off` as false).
    let v = match (now, v) {
        (ParameterType::Double, ParamValue::Integer(i)) => ParamValue::Double(i as f64),
        (ParameterType::String, ParamValue::Bool(b)) if name == "calibration.commissioning" => {
            ParamValue::String(if b { "learn" } else { "off" }.into())
        }
        (_, v) => v,
    };
    if to_ros(&v).to_parameter_type() != now {
        return Err(format!(
            "parameter {name} = {v}: its type is {}, not {}",
            type_name(now),
            v.type_name()
        ));
    }
    settings.apply_param(name, &v).map_err(|e| e.to_string())?;
    Ok(v)
}

/// A parameter type's name as ROS 2 says it.
fn type_name(t: ParameterType) -> &'static str {
    match t {
        ParameterType::NotSet => "not set",
        ParameterType::Bool => "bool",
        ParameterType::Integer => "integer",
        ParameterType::Double => "double",
        ParameterType::String => "string",
        ParameterType::ByteArray => "byte_array",
        ParameterType::BoolArray => "bool_array",
        ParameterType::IntegerArray => "integer_array",
        ParameterType::DoubleArray => "double_array",
        ParameterType::StringArray => "string_array",
    }
}

/// Sets an admitted parameter through the node (validator, set action, `/parameter_events`).
fn set(
    node: &Node,
    p: Parameter,
    v: ParamValue,
    unannounced: &mut Vec<(String, ParamValue)>,
) -> Result<(), String> {
    node.set_parameter(&p.name, to_ros(&v))?;
    if p.name == USE_SIM_TIME {
        unannounced.push((p.name, v));
    }
    Ok(())
}
