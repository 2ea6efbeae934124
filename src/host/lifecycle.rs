//! The lifecycle of a managed node over DDS: the `lifecycle_msgs` services rclcpp_lifecycle and
//! rclpy.lifecycle serve (`ros2 lifecycle`, nav2's lifecycle manager call them) and the
//! `transition_event` publication, for the state machine of [`crate::node::lifecycle`].
//!
//! | name | type | QoS |
//! |---|---|---|
//! | `<node>/change_state` | lifecycle_msgs/ChangeState | reliable, volatile, keep-last 10 |
//! | `<node>/get_state` | lifecycle_msgs/GetState | reliable, volatile, keep-last 10 |
//! | `<node>/get_available_states` | lifecycle_msgs/GetAvailableStates | reliable, volatile, keep-last 10 |
//! | `<node>/get_available_transitions` | lifecycle_msgs/GetAvailableTransitions | reliable, volatile, keep-last 10 |
//! | `<node>/get_transition_graph` | lifecycle_msgs/GetAvailableTransitions | reliable, volatile, keep-last 10 |
//! | `<node>/transition_event` (out) | lifecycle_msgs/TransitionEvent | reliable, volatile, keep-last 10 |
//!
//! (rcl_lifecycle's QoS: the services default for the services, the default profile for the
//! publisher.) The `Node` is not `Send` and the machine lives in the event loop: every request
//! goes there over a channel with a oneshot for the answer, as [`crate::host::trigger`] does.

use ros2_client::{Message, MessageTypeName, Name, Node, Publisher, ServiceTypeName};
use serde::{Deserialize, Serialize};
use tokio::sync::{mpsc, oneshot};

use crate::host::service::forward_service;
use crate::node::lifecycle::{self as lc, Edge, Lifecycle, Request};

/// `lifecycle_msgs/msg/State`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct State {
    pub id: u8,
    pub label: String,
}

/// `lifecycle_msgs/msg/Transition`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Transition {
    pub id: u8,
    pub label: String,
}

/// `lifecycle_msgs/msg/TransitionDescription`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TransitionDescription {
    pub transition: Transition,
    pub start_state: State,
    pub goal_state: State,
}

/// `lifecycle_msgs/msg/TransitionEvent`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TransitionEvent {
    /// When the step was taken [ns since the epoch] (rcl_lifecycle leaves it 0).
    pub timestamp: u64,
    pub transition: Transition,
    pub start_state: State,
    pub goal_state: State,
}

/// `lifecycle_msgs/srv/ChangeState` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    pub transition: Transition,
}

/// `lifecycle_msgs/srv/ChangeState` response.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    pub success: bool,
}

/// The request of `GetState`, `GetAvailableStates` and `GetAvailableTransitions`: empty (CDR
/// needs one member; rosidl names it so).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EmptyRequest {
    pub structure_needs_at_least_one_member: u8,
}

/// `lifecycle_msgs/srv/GetState` request.
pub type GetStateRequest = EmptyRequest;
/// `lifecycle_msgs/srv/GetAvailableStates` request.
pub type GetAvailableStatesRequest = EmptyRequest;
/// `lifecycle_msgs/srv/GetAvailableTransitions` request.
pub type GetAvailableTransitionsRequest = EmptyRequest;

/// `lifecycle_msgs/srv/GetState` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetStateResponse {
    pub current_state: State,
}

/// `lifecycle_msgs/srv/GetAvailableStates` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    pub available_states: Vec<State>,
}

/// `lifecycle_msgs/srv/GetAvailableTransitions` response (also `get_transition_graph`'s).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetAvailableTransitionsResponse {
    pub available_transitions: Vec<TransitionDescription>,
}

impl Message for State {}
impl Message for Transition {}
impl Message for TransitionDescription {}
impl Message for TransitionEvent {}
impl Message for ChangeStateRequest {}
impl Message for ChangeStateResponse {}
impl Message for EmptyRequest {}
impl Message for GetStateResponse {}
impl Message for GetAvailableStatesResponse {}
impl Message for GetAvailableTransitionsResponse {}

impl From<lc::State> for State {
    fn from(s: lc::State) -> Self {
        State {
            id: s.id(),
            label: s.label().into(),
        }
    }
}

impl From<&Edge> for Transition {
    fn from(e: &Edge) -> Self {
        Transition {
            id: e.id,
            label: e.label.into(),
        }
    }
}

impl From<&Edge> for TransitionDescription {
    fn from(e: &Edge) -> Self {
        TransitionDescription {
            transition: e.into(),
            start_state: e.start.into(),
            goal_state: e.goal.into(),
        }
    }
}

impl Transition {
    /// What this asks [`Lifecycle::begin`] for: the label if there is one, else the id (rclcpp).
    pub fn request(&self) -> Request<'_> {
        Request::of(self.id, &self.label)
    }
}

/// A `change_state` call on its way to the event loop, with the way back for the answer.
#[derive(Debug)]
pub struct ChangeRequest {
    pub transition: Transition,
    pub reply: oneshot::Sender<ChangeStateResponse>,
}

impl ChangeRequest {
    /// What the call asks [`Lifecycle::begin`] for.
    pub fn request(&self) -> Request<'_> {
        self.transition.request()
    }

    /// Answers the caller: `success` as rclcpp answers it (the callback returned SUCCESS; false for
    /// a refused transition).
    pub fn respond(self, success: bool) {
        let _ = self.reply.send(ChangeStateResponse { success });
    }
}

/// A call of one of the lifecycle services, for the event loop.
#[derive(Debug)]
pub enum LifecycleRequest {
    /// `change_state`: the loop runs it (see [`serve_lifecycle`]).
    Change(ChangeRequest),
    /// `get_state`.
    Get(oneshot::Sender<GetStateResponse>),
    /// `get_available_states`.
    States(oneshot::Sender<GetAvailableStatesResponse>),
    /// `get_available_transitions`.
    Transitions(oneshot::Sender<GetAvailableTransitionsResponse>),
    /// `get_transition_graph`.
    Graph(oneshot::Sender<GetAvailableTransitionsResponse>),
}

/// Answers the read-only calls from `lifecycle`; gives a `change_state` call back to the caller,
/// which runs it: `begin`, the callback, `finish`, [`LifecyclePublisher::publish_steps`], then
/// [`ChangeRequest::respond`].
pub fn answer_query(lifecycle: &Lifecycle, req: LifecycleRequest) -> Option<ChangeRequest> {
    let descriptions = |edges: &[Edge]| GetAvailableTransitionsResponse {
        available_transitions: edges.iter().map(TransitionDescription::from).collect(),
    };
    match req {
        LifecycleRequest::Change(c) => return Some(c),
        LifecycleRequest::Get(reply) => {
            let _ = reply.send(GetStateResponse {
                current_state: lifecycle.state().into(),
            });
        }
        LifecycleRequest::States(reply) => {
            let _ = reply.send(GetAvailableStatesResponse {
                available_states: lc::State::ALL.into_iter().map(State::from).collect(),
            });
        }
        LifecycleRequest::Transitions(reply) => {
            let _ = reply.send(descriptions(&lifecycle.available_transitions()));
        }
        LifecycleRequest::Graph(reply) => {
            let _ = reply.send(descriptions(lifecycle.transition_graph()));
        }
    }
    None
}

/// The `transition_event` publisher of a managed node.
pub struct LifecyclePublisher {
    topic: String,
    publisher: Publisher<TransitionEvent>,
}

impl LifecyclePublisher {
    /// Publishes one step: `transition` took the node from `start` to `goal` at `stamp_ns` [ns
    /// since the epoch].
    pub async fn publish_event(
        &self,
        start: lc::State,
        goal: lc::State,
        transition: Transition,
        stamp_ns: u64,
    ) -> Result<(), String> {
        let ev = TransitionEvent {
            timestamp: stamp_ns,
            transition,
            start_state: start.into(),
            goal_state: goal.into(),
        };
        self.publisher
            .async_publish(ev)
            .await
            .map_err(|e| format!("{}: {e:?}", self.topic))
    }

    /// Publishes every step of [`Lifecycle::take_steps`], in order (a change is two steps, start →
    /// transition state → goal, as rcl_lifecycle publishes it; an error three). The first failure
    /// is returned; the steps after it are still published.
    pub async fn publish_steps(&self, steps: &[Edge], stamp_ns: u64) -> Result<(), String> {
        let mut first_error = Ok(());
        for e in steps {
            let r = self
                .publish_event(e.start, e.goal, e.into(), stamp_ns)
                .await;
            if first_error.is_ok() {
                first_error = r;
            }
        }
        first_error
    }
}

/// A `builtin_interfaces/Time` as `TransitionEvent::timestamp` [ns since the epoch] (0 before it).
pub fn stamp_ns(t: crate::msgs::Time) -> u64 {
    (t.sec.max(0) as u64) * 1_000_000_000 + u64::from(t.nanosec)
}

/// Serves the five lifecycle services of the node `fqn` (e.g. `/gearbox_monitor`) on `node` and
/// creates its `transition_event` publisher. Each call goes to the event loop through `tx` as
/// `wrap(request)`; the loop answers the read-only ones with [`answer_query`] and runs a change
/// itself (see [`answer_query`]). An error names the service or topic.
pub fn serve_lifecycle<E: Send + 'static>(
    node: &mut Node,
    fqn: &str,
    tx: mpsc::UnboundedSender<E>,
    wrap: fn(LifecycleRequest) -> E,
) -> Result<LifecyclePublisher, String> {
    serve(
        node,
        fqn,
        "change_state",
        "ChangeState",
        tx.clone(),
        wrap,
        |r: ChangeStateRequest, reply| {
            LifecycleRequest::Change(ChangeRequest {
                transition: r.transition,
                reply,
            })
        },
        ChangeStateResponse::default,
    )?;
    serve(
        node,
        fqn,
        "get_state",
        "GetState",
        tx.clone(),
        wrap,
        |_: GetStateRequest, reply| LifecycleRequest::Get(reply),
        || GetStateResponse {
            current_state: lc::State::Unknown.into(),
        },
    )?;
    serve(
        node,
        fqn,
        "get_available_states",
        "GetAvailableStates",
        tx.clone(),
        wrap,
        |_: GetAvailableStatesRequest, reply| LifecycleRequest::States(reply),
        GetAvailableStatesResponse::default,
    )?;
    serve(
        node,
        fqn,
        "get_available_transitions",
        "GetAvailableTransitions",
        tx.clone(),
        wrap,
        |_: GetAvailableTransitionsRequest, reply| LifecycleRequest::Transitions(reply),
        GetAvailableTransitionsResponse::default,
    )?;
    serve(
        node,
        fqn,
        "get_transition_graph",
        "GetAvailableTransitions",
        tx,
        wrap,
        |_: GetAvailableTransitionsRequest, reply| LifecycleRequest::Graph(reply),
        GetAvailableTransitionsResponse::default,
    )?;
    let topic = format!("{fqn}/transition_event");
    let qos = crate::host::qos::reliable_qos(10);
    let name = Name::parse(&topic).map_err(|e| format!("topic name {topic}: {e:?}"))?;
    let t = node
        .create_topic(
            &name,
            MessageTypeName::new("lifecycle_msgs", "TransitionEvent"),
            &qos,
        )
        .map_err(|e| format!("topic {topic}: {e:?}"))?;
    let publisher = node
        .create_publisher(&t, Some(qos))
        .map_err(|e| format!("publisher {topic}: {e:?}"))?;
    Ok(LifecyclePublisher { topic, publisher })
}

/// One service `<fqn>/<service>` of type `lifecycle_msgs/<ty>`: each request goes to the loop as
/// `wrap(make(request, reply))`; the answer goes back, or `fallback()` once the loop is gone.
#[allow(clippy::too_many_arguments)]
fn serve<Req, Resp, E>(
    node: &mut Node,
    fqn: &str,
    service: &str,
    ty: &str,
    tx: mpsc::UnboundedSender<E>,
    wrap: fn(LifecycleRequest) -> E,
    make: fn(Req, oneshot::Sender<Resp>) -> LifecycleRequest,
    fallback: fn() -> Resp,
) -> Result<(), String>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
    E: Send + 'static,
{
    forward_service(
        node,
        &format!("{fqn}/{service}"),
        ServiceTypeName::new("lifecycle_msgs", ty),
        tx,
        move |req, reply| wrap(make(req, reply)),
        Some(fallback),
    )
    .map(drop)
}

#[cfg(test)]
mod tests {
    use super::*;
    use byteorder::LittleEndian;

    /// CDR of rclpy (`rclpy.serialization.serialize_message`, FastCDR, ROS 2 Jazzy) for the
    /// same values, hex, with the 4-byte encapsulation header. Bytes in `[..]` are padding, which
    /// FastCDR leaves uninitialised: ours must be zero there; a trailing group may be absent from
    /// ours (FastDDS pads the payload to 4 bytes).
    const RCLPY: &[(&str, &str)] = &[
        (
            "change_req",
            "00010000 03[550000] 09000000 616374697661746500",
        ),
        ("change_resp", "00010000 01[550000]"),
        ("get_req", "00010000 00[550000]"),
        (
            "get_resp",
            "00010000 02[550000] 09000000 696e61637469766500",
        ),
        (
            "states_resp",
            "00010000 02000000 00[000000] 08000000 756e6b6e6f776e00 \
             0f[3a3a47] 10000000 6572726f7270726f63657373696e6700",
        ),
        (
            "trans_resp",
            "00010000 02000000 \
             01[000000] 0a000000 636f6e66696775726500 01[3f] 0d000000 756e636f6e66696775726564 00 \
             0a[0000] 0c000000 636f6e6669677572696e6700 \
             05[4c9542] 09000000 73687574646f776e00 01[1c3f] 0d000000 756e636f6e66696775726564 00 \
             0c[0000] 0d000000 7368757474696e67646f776e00",
        ),
        (
            "event",
            "00010000 141ac3f41a9d9717 0a[000000] 13000000 7472616e736974696f6e5f7375636365737300 \
             0a 0c000000 636f6e6669677572696e6700 02[000000] 09000000 696e61637469766500",
        ),
    ];

    /// The bytes of a case, and which of them are padding.
    fn parse(hex: &str) -> Vec<(u8, bool)> {
        let mut out = Vec::new();
        let mut pad = false;
        let mut digits = String::new();
        for c in hex.chars() {
            match c {
                '[' => pad = true,
                ']' => pad = false,
                c if c.is_ascii_hexdigit() => {
                    digits.push(c);
                    if digits.len() == 2 {
                        out.push((u8::from_str_radix(&digits, 16).unwrap(), pad));
                        digits.clear();
                    }
                }
                _ => {}
            }
        }
        assert!(digits.is_empty(), "odd hex digits in {hex}");
        out
    }

    fn check<T>(name: &str, v: T)
    where
        T: Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
    {
        let want = parse(RCLPY.iter().find(|c| c.0 == name).unwrap().1);
        let mut ours = vec![0x00, 0x01, 0x00, 0x00];
        ours.extend(cdr_encoding::to_vec::<T, LittleEndian>(&v).unwrap());
        let trailing = want.iter().rev().take_while(|b| b.1).count();
        assert!(
            ours.len() == want.len() || ours.len() == want.len() - trailing,
            "{name}: {} bytes, rclpy {} ({trailing} of padding at the end)",
            ours.len(),
            want.len()
        );
        for (i, (&b, &(w, pad))) in ours.iter().zip(&want).enumerate() {
            if pad {
                assert_eq!(b, 0, "{name}: padding byte {i}");
            } else {
                assert_eq!(b, w, "{name}: byte {i}: ours {b:#04x}, rclpy {w:#04x}");
            }
        }
        // rclpy's bytes, padding and all, read back to the same value.
        let theirs: Vec<u8> = want.iter().map(|b| b.0).collect();
        let (back, _) = cdr_encoding::from_bytes::<T, LittleEndian>(&theirs[4..]).unwrap();
        assert_eq!(back, v, "{name} read back from rclpy's bytes");
    }

    fn st(id: u8, label: &str) -> State {
        State {
            id,
            label: label.into(),
        }
    }

    fn tr(id: u8, label: &str) -> Transition {
        Transition {
            id,
            label: label.into(),
        }
    }

    #[test]
    fn cdr_is_rclpys_byte_for_byte() {
        check(
            "change_req",
            ChangeStateRequest {
                transition: tr(3, "activate"),
            },
        );
        check("change_resp", ChangeStateResponse { success: true });
        check("get_req", GetStateRequest::default());
        check(
            "get_resp",
            GetStateResponse {
                current_state: st(2, "inactive"),
            },
        );
        check(
            "states_resp",
            GetAvailableStatesResponse {
                available_states: vec![st(0, "unknown"), st(15, "errorprocessing")],
            },
        );
        let graph = lc::transition_graph();
        let from_graph = |id: u8| {
            graph
                .iter()
                .find(|e| e.id == id)
                .map(TransitionDescription::from)
        };
        check(
            "trans_resp",
            GetAvailableTransitionsResponse {
                available_transitions: vec![from_graph(1).unwrap(), from_graph(5).unwrap()],
            },
        );
        check(
            "event",
            TransitionEvent {
                timestamp: 1_700_000_123_456_789_012,
                transition: tr(10, "transition_success"),
                start_state: st(10, "configuring"),
                goal_state: st(2, "inactive"),
            },
        );
    }

    #[test]
    fn queries_are_answered_from_the_machine() {
        let mut l = Lifecycle::new();
        let ask = |l: &Lifecycle| {
            let (tx, mut rx) = oneshot::channel();
            assert!(answer_query(l, LifecycleRequest::Get(tx)).is_none());
            rx.try_recv().unwrap().current_state
        };
        assert_eq!(ask(&l), st(1, "unconfigured"));
        let (tx, mut rx) = oneshot::channel();
        answer_query(&l, LifecycleRequest::Transitions(tx));
        let t = rx.try_recv().unwrap().available_transitions;
        assert_eq!(
            t.iter()
                .map(|d| (d.transition.id, d.start_state.id, d.goal_state.id))
                .collect::<Vec<_>>(),
            [(1, 1, 10), (5, 1, 12)]
        );
        let (tx, mut rx) = oneshot::channel();
        answer_query(&l, LifecycleRequest::Graph(tx));
        assert_eq!(rx.try_recv().unwrap().available_transitions.len(), 25);
        let (tx, mut rx) = oneshot::channel();
        answer_query(&l, LifecycleRequest::States(tx));
        assert_eq!(rx.try_recv().unwrap().available_states.len(), 11);
        // A change comes back to the caller, which runs it.
        let (reply, mut answer) = oneshot::channel();
        let c = answer_query(
            &l,
            LifecycleRequest::Change(ChangeRequest {
                transition: tr(0, "configure"),
                reply,
            }),
        )
        .expect("a change is the loop's");
        assert!(l.begin(c.request()).is_ok());
        assert_eq!(ask(&l), st(10, "configuring"));
        l.finish(true);
        c.respond(true);
        assert!(answer.try_recv().unwrap().success);
        assert_eq!(ask(&l), st(2, "inactive"));
    }

    #[test]
    fn stamps_in_nanoseconds() {
        let t = crate::msgs::Time {
            sec: 1_700_000_123,
            nanosec: 456_789_012,
        };
        assert_eq!(stamp_ns(t), 1_700_000_123_456_789_012);
        assert_eq!(
            stamp_ns(crate::msgs::Time {
                sec: -1,
                nanosec: 5
            }),
            5
        );
    }
}
