//! The managed-node state machine of ROS 2 (design.ros2.org/articles/node_lifecycle.html), as
//! `rcl_lifecycle` implements it for rclcpp_lifecycle and rclpy.lifecycle, with the ids of
//! `lifecycle_msgs`. Pure: no DDS, no clock; the node's event loop drives it (and
//! [`crate::host::lifecycle`] serves it over the `lifecycle_msgs` services).
//!
//! A change is two steps: [`Lifecycle::begin`] takes a transition available from the primary state
//! and moves to its transition state (`configure`: Unconfigured → Configuring) and says which
//! callback to run; [`Lifecycle::finish`] (or [`Lifecycle::error`]) moves on by the callback's
//! result (success: the goal state; failure: back to the start state; error: ErrorProcessing, then
//! Unconfigured, or Finalized if that fails too). Every step taken is an edge of
//! [`transition_graph`], kept for the `transition_event` publications ([`Lifecycle::take_steps`]).

use std::fmt;

/// A state of the machine, with its `lifecycle_msgs/msg/State` id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum State {
    Unknown = 0,
    Unconfigured = 1,
    Inactive = 2,
    Active = 3,
    Finalized = 4,
    Configuring = 10,
    CleaningUp = 11,
    ShuttingDown = 12,
    Activating = 13,
    Deactivating = 14,
    ErrorProcessing = 15,
}

impl State {
    /// Every state, in the order of `get_available_states` (rcl registers `unknown` too).
    pub const ALL: [State; 11] = [
        State::Unknown,
        State::Unconfigured,
        State::Inactive,
        State::Active,
        State::Finalized,
        State::Configuring,
        State::CleaningUp,
        State::ShuttingDown,
        State::Activating,
        State::Deactivating,
        State::ErrorProcessing,
    ];

    /// The `lifecycle_msgs/msg/State` id.
    pub fn id(self) -> u8 {
        self as u8
    }

    /// The label rcl_lifecycle gives it (`ros2 lifecycle get` prints it).
    pub fn label(self) -> &'static str {
        match self {
            State::Unknown => "unknown",
            State::Unconfigured => "unconfigured",
            State::Inactive => "inactive",
            State::Active => "active",
            State::Finalized => "finalized",
            State::Configuring => "configuring",
            State::CleaningUp => "cleaningup",
            State::ShuttingDown => "shuttingdown",
            State::Activating => "activating",
            State::Deactivating => "deactivating",
            State::ErrorProcessing => "errorprocessing",
        }
    }

    /// The state of a `lifecycle_msgs/msg/State` id.
    pub fn from_id(id: u8) -> Option<State> {
        State::ALL.into_iter().find(|s| s.id() == id)
    }

    /// The primary state this is, if it is one (not Unknown, not a transition state).
    pub fn primary(self) -> Option<Primary> {
        Some(match self {
            State::Unconfigured => Primary::Unconfigured,
            State::Inactive => Primary::Inactive,
            State::Active => Primary::Active,
            State::Finalized => Primary::Finalized,
            _ => return None,
        })
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({})", self.label(), self.id())
    }
}

/// A primary state: where the node rests between transitions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Primary {
    Unconfigured,
    Inactive,
    Active,
    Finalized,
}

impl From<Primary> for State {
    fn from(p: Primary) -> State {
        match p {
            Primary::Unconfigured => State::Unconfigured,
            Primary::Inactive => State::Inactive,
            Primary::Active => State::Active,
            Primary::Finalized => State::Finalized,
        }
    }
}

/// The callback the node runs in a transition state (rclcpp's `on_configure`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Callback {
    /// Configuring: build what the node needs (the surrogates), publish nothing yet.
    Configure,
    /// CleaningUp: drop what configure built.
    Cleanup,
    /// Activating: start publishing.
    Activate,
    /// Deactivating: stop publishing.
    Deactivate,
    /// ShuttingDown (from any primary state but Finalized): release everything.
    Shutdown,
}

/// `lifecycle_msgs/msg/Transition` ids.
pub mod id {
    pub const CONFIGURE: u8 = 1;
    pub const CLEANUP: u8 = 2;
    pub const ACTIVATE: u8 = 3;
    pub const DEACTIVATE: u8 = 4;
    pub const UNCONFIGURED_SHUTDOWN: u8 = 5;
    pub const INACTIVE_SHUTDOWN: u8 = 6;
    pub const ACTIVE_SHUTDOWN: u8 = 7;
    pub const ON_CONFIGURE_SUCCESS: u8 = 10;
    pub const ON_CONFIGURE_FAILURE: u8 = 11;
    pub const ON_CONFIGURE_ERROR: u8 = 12;
    pub const ON_CLEANUP_SUCCESS: u8 = 20;
    pub const ON_CLEANUP_FAILURE: u8 = 21;
    pub const ON_CLEANUP_ERROR: u8 = 22;
    pub const ON_ACTIVATE_SUCCESS: u8 = 30;
    pub const ON_ACTIVATE_FAILURE: u8 = 31;
    pub const ON_ACTIVATE_ERROR: u8 = 32;
    pub const ON_DEACTIVATE_SUCCESS: u8 = 40;
    pub const ON_DEACTIVATE_FAILURE: u8 = 41;
    pub const ON_DEACTIVATE_ERROR: u8 = 42;
    pub const ON_SHUTDOWN_SUCCESS: u8 = 50;
    pub const ON_SHUTDOWN_FAILURE: u8 = 51;
    pub const ON_SHUTDOWN_ERROR: u8 = 52;
    pub const ON_ERROR_SUCCESS: u8 = 60;
    pub const ON_ERROR_FAILURE: u8 = 61;
    pub const ON_ERROR_ERROR: u8 = 62;
}

/// An edge of the graph (`lifecycle_msgs/msg/TransitionDescription`): a transition and the states
/// it goes from and to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Edge {
    /// The `lifecycle_msgs/msg/Transition` id.
    pub id: u8,
    /// rcl's label: `configure`, ..., `shutdown` for the requested ones, `transition_success`,
    /// `transition_failure`, `transition_error` for the callback results.
    pub label: &'static str,
    pub start: State,
    pub goal: State,
}

const fn edge(id: u8, label: &'static str, start: State, goal: State) -> Edge {
    Edge {
        id,
        label,
        start,
        goal,
    }
}

const SUCCESS: &str = "transition_success";
const FAILURE: &str = "transition_failure";
const ERROR: &str = "transition_error";

/// The whole graph, in rcl_lifecycle's order (`get_transition_graph` answers it).
#[rustfmt::skip]
const GRAPH: [Edge; 25] = {
    use State::*;
    [
        edge(id::CONFIGURE, "configure", Unconfigured, Configuring),
        edge(id::ON_CONFIGURE_SUCCESS, SUCCESS, Configuring, Inactive),
        edge(id::ON_CONFIGURE_FAILURE, FAILURE, Configuring, Unconfigured),
        edge(id::ON_CONFIGURE_ERROR, ERROR, Configuring, ErrorProcessing),
        edge(id::CLEANUP, "cleanup", Inactive, CleaningUp),
        edge(id::ON_CLEANUP_SUCCESS, SUCCESS, CleaningUp, Unconfigured),
        edge(id::ON_CLEANUP_FAILURE, FAILURE, CleaningUp, Inactive),
        edge(id::ON_CLEANUP_ERROR, ERROR, CleaningUp, ErrorProcessing),
        edge(id::ACTIVATE, "activate", Inactive, Activating),
        edge(id::ON_ACTIVATE_SUCCESS, SUCCESS, Activating, Active),
        edge(id::ON_ACTIVATE_FAILURE, FAILURE, Activating, Inactive),
        edge(id::ON_ACTIVATE_ERROR, ERROR, Activating, ErrorProcessing),
        edge(id::DEACTIVATE, "deactivate", Active, Deactivating),
        edge(id::ON_DEACTIVATE_SUCCESS, SUCCESS, Deactivating, Inactive),
        edge(id::ON_DEACTIVATE_FAILURE, FAILURE, Deactivating, Active),
        edge(id::ON_DEACTIVATE_ERROR, ERROR, Deactivating, ErrorProcessing),
        edge(id::UNCONFIGURED_SHUTDOWN, "shutdown", Unconfigured, ShuttingDown),
        edge(id::INACTIVE_SHUTDOWN, "shutdown", Inactive, ShuttingDown),
        edge(id::ACTIVE_SHUTDOWN, "shutdown", Active, ShuttingDown),
        edge(id::ON_SHUTDOWN_SUCCESS, SUCCESS, ShuttingDown, Finalized),
        edge(id::ON_SHUTDOWN_FAILURE, FAILURE, ShuttingDown, Finalized),
        edge(id::ON_SHUTDOWN_ERROR, ERROR, ShuttingDown, ErrorProcessing),
        edge(id::ON_ERROR_SUCCESS, SUCCESS, ErrorProcessing, Unconfigured),
        edge(id::ON_ERROR_FAILURE, FAILURE, ErrorProcessing, Finalized),
        edge(id::ON_ERROR_ERROR, ERROR, ErrorProcessing, Finalized),
    ]
};

/// Every transition of the machine, in rcl_lifecycle's order.
pub fn transition_graph() -> &'static [Edge] {
    &GRAPH
}

/// The edges leaving `state`, in graph order (`get_available_transitions` in that state).
pub fn transitions_from(state: State) -> impl Iterator<Item = Edge> {
    GRAPH.into_iter().filter(move |e| e.start == state)
}

/// A `ChangeState` request: by id, or by label. In a `lifecycle_msgs/msg/Transition` a non-empty
/// label takes precedence over the id, as in rclcpp and rclpy ([`Request::of`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request<'a> {
    Id(u8),
    Label(&'a str),
}

impl<'a> Request<'a> {
    /// The request a `Transition { id, label }` message makes.
    pub fn of(id: u8, label: &'a str) -> Self {
        if label.is_empty() {
            Request::Id(id)
        } else {
            Request::Label(label)
        }
    }
}

impl From<u8> for Request<'_> {
    fn from(id: u8) -> Self {
        Request::Id(id)
    }
}

impl<'a> From<&'a str> for Request<'a> {
    fn from(label: &'a str) -> Self {
        Request::Label(label)
    }
}

impl fmt::Display for Request<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Request::Id(id) => match GRAPH.iter().find(|e| e.id == *id) {
                Some(e) => write!(f, "transition `{}` ({id})", e.label),
                None => write!(f, "transition id {id}"),
            },
            Request::Label(l) => write!(f, "transition `{l}`"),
        }
    }
}

/// Why [`Lifecycle::begin`] refused a transition.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Refused {
    /// Not a transition of the current state (or no transition at all).
    #[error("{request} is not available from state {state}; available: {available}")]
    NotAvailable {
        request: String,
        state: State,
        available: String,
    },
    /// A transition is under way (the node is in a transition state).
    #[error("{request} refused: transition `{in_progress}` is in progress (state {state})")]
    InProgress {
        request: String,
        in_progress: &'static str,
        state: State,
    },
}

/// How a transition's callback ended (rclcpp's `CallbackReturn`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Success,
    /// The callback declined: back to the start state (shutdown still finalizes).
    Failure,
    /// The callback failed badly: ErrorProcessing, whose own handling (`recovered`) leads to
    /// Unconfigured, or to Finalized when it fails too.
    Error {
        recovered: bool,
    },
}

/// The machine: the state in force, the transition under way and the steps not yet published.
#[derive(Debug, Clone)]
pub struct Lifecycle {
    state: State,
    /// The requested edge under way (start primary → transition state).
    current: Option<Edge>,
    steps: Vec<Edge>,
}

impl Default for Lifecycle {
    fn default() -> Self {
        Self::new()
    }
}

impl Lifecycle {
    /// A new managed node: Unconfigured.
    pub fn new() -> Self {
        Lifecycle {
            state: State::Unconfigured,
            current: None,
            steps: Vec::new(),
        }
    }

    /// The state in force (a transition state while a callback runs).
    pub fn state(&self) -> State {
        self.state
    }

    /// The primary state, or `None` while a transition is under way.
    pub fn primary(&self) -> Option<Primary> {
        self.state.primary()
    }

    /// The transition under way, if any: its id, label, start (primary) and transition state.
    pub fn in_progress(&self) -> Option<Edge> {
        self.current
    }

    /// The transitions available now, as `get_available_transitions` answers (in a transition
    /// state, the callback results rcl lists; [`Lifecycle::begin`] takes none of those).
    pub fn available_transitions(&self) -> Vec<Edge> {
        transitions_from(self.state).collect()
    }

    /// Every transition of the machine.
    pub fn transition_graph(&self) -> &'static [Edge] {
        transition_graph()
    }

    /// Starts a transition: moves to its transition state and says which callback to run.
    /// Refuses one not available from the current primary state (Finalized has none), a label or
    /// id that names no transition, and any request while a transition is in progress.
    pub fn begin<'a>(&mut self, request: impl Into<Request<'a>>) -> Result<Callback, Refused> {
        let request = request.into();
        if let Some(cur) = self.current {
            return Err(Refused::InProgress {
                request: request.to_string(),
                in_progress: cur.label,
                state: self.state,
            });
        }
        let found = transitions_from(self.state).find(|e| match request {
            Request::Id(id) => e.id == id,
            Request::Label(l) => e.label == l,
        });
        let Some(e) = found else {
            let available: Vec<String> = transitions_from(self.state)
                .map(|e| format!("`{}` ({})", e.label, e.id))
                .collect();
            return Err(Refused::NotAvailable {
                request: request.to_string(),
                state: self.state,
                available: if available.is_empty() {
                    "none".into()
                } else {
                    available.join(", ")
                },
            });
        };
        let callback = match e.goal {
            State::Configuring => Callback::Configure,
            State::CleaningUp => Callback::Cleanup,
            State::Activating => Callback::Activate,
            State::Deactivating => Callback::Deactivate,
            _ => Callback::Shutdown,
        };
        self.step(e);
        self.current = Some(e);
        Ok(callback)
    }

    /// Ends the transition under way by its callback's result: success → the goal state, failure
    /// → back to the start state (shutdown: Finalized all the same). Returns the primary state now
    /// in force; without a transition under way it changes nothing.
    pub fn finish(&mut self, success: bool) -> Primary {
        self.finish_with(if success {
            Outcome::Success
        } else {
            Outcome::Failure
        })
    }

    /// Ends the transition under way by an error of its callback: ErrorProcessing, then
    /// Unconfigured if the node `recovered` (rclcpp's `on_error` returned SUCCESS), Finalized if not.
    pub fn error(&mut self, recovered: bool) -> Primary {
        self.finish_with(Outcome::Error { recovered })
    }

    /// Ends the transition under way with `outcome` (see [`Lifecycle::finish`], [`Lifecycle::error`]).
    pub fn finish_with(&mut self, outcome: Outcome) -> Primary {
        if self.current.take().is_none() {
            return self.state.primary().unwrap_or(Primary::Unconfigured);
        }
        let label = match outcome {
            Outcome::Success => SUCCESS,
            Outcome::Failure => FAILURE,
            Outcome::Error { .. } => ERROR,
        };
        self.follow(label);
        if let Outcome::Error { recovered } = outcome {
            self.follow(if recovered { SUCCESS } else { FAILURE });
        }
        self.state.primary().unwrap_or(Primary::Unconfigured)
    }

    /// The steps taken since the last call (each an edge: a `transition_event` to publish), oldest
    /// first.
    pub fn take_steps(&mut self) -> Vec<Edge> {
        std::mem::take(&mut self.steps)
    }

    /// Takes the callback-result edge `label` out of the current transition state.
    fn follow(&mut self, label: &str) {
        if let Some(e) = transitions_from(self.state).find(|e| e.label == label) {
            self.step(e);
        }
    }

    fn step(&mut self, e: Edge) {
        self.state = e.goal;
        self.steps.push(e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// design.ros2.org/articles/node_lifecycle.html, written out: from each primary state, the
    /// transitions that may be requested, their transition state, and the primary state reached
    /// on success and on failure (§Primary States, §Transition States, §Transitions). An error in
    /// any callback goes to ErrorProcessing; its success reaches Unconfigured, its failure
    /// Finalized. Finalized accepts nothing.
    ///
    /// | from         | transition (id)           | via          | success      | failure      |
    /// |--------------|---------------------------|--------------|--------------|--------------|
    /// | Unconfigured | configure (1)             | Configuring  | Inactive     | Unconfigured |
    /// | Unconfigured | shutdown (5)              | ShuttingDown | Finalized    | Finalized    |
    /// | Inactive     | cleanup (2)               | CleaningUp   | Unconfigured | Inactive     |
    /// | Inactive     | activate (3)              | Activating   | Active       | Inactive     |
    /// | Inactive     | shutdown (6)              | ShuttingDown | Finalized    | Finalized    |
    /// | Active       | deactivate (4)            | Deactivating | Inactive     | Active       |
    /// | Active       | shutdown (7)              | ShuttingDown | Finalized    | Finalized    |
    #[rustfmt::skip]
    const ARTICLE: [(State, &str, u8, State, State, State); 7] = {
        use State::*;
        [
            (Unconfigured, "configure", 1, Configuring, Inactive, Unconfigured),
            (Unconfigured, "shutdown", 5, ShuttingDown, Finalized, Finalized),
            (Inactive, "cleanup", 2, CleaningUp, Unconfigured, Inactive),
            (Inactive, "activate", 3, Activating, Active, Inactive),
            (Inactive, "shutdown", 6, ShuttingDown, Finalized, Finalized),
            (Active, "deactivate", 4, Deactivating, Inactive, Active),
            (Active, "shutdown", 7, ShuttingDown, Finalized, Finalized),
        ]
    };

    const PRIMARY: [Primary; 4] = [
        Primary::Unconfigured,
        Primary::Inactive,
        Primary::Active,
        Primary::Finalized,
    ];

    /// A machine brought to `p` by successful transitions.
    fn at(p: Primary) -> Lifecycle {
        let mut l = Lifecycle::new();
        let path: &[u8] = match p {
            Primary::Unconfigured => &[],
            Primary::Inactive => &[1],
            Primary::Active => &[1, 3],
            Primary::Finalized => &[5],
        };
        for &id in path {
            l.begin(id).unwrap();
            l.finish(true);
        }
        assert_eq!(l.state(), State::from(p));
        l.take_steps();
        l
    }

    #[test]
    fn every_request_from_every_primary_state_against_the_article() {
        for p in PRIMARY {
            let from = State::from(p);
            for id in 0..=u8::MAX {
                let row = ARTICLE.iter().find(|r| r.0 == from && r.2 == id);
                for outcome in [true, false] {
                    let mut l = at(p);
                    let got = l.begin(id);
                    match row {
                        Some(&(_, label, _, via, ok, failed)) => {
                            assert!(got.is_ok(), "{label} ({id}) from {from}: {got:?}");
                            assert_eq!(l.state(), via, "{label} from {from}");
                            let end = State::from(l.finish(outcome));
                            assert_eq!(end, if outcome { ok } else { failed }, "{label} {outcome}");
                            let steps = l.take_steps();
                            assert_eq!(steps.len(), 2);
                            assert_eq!((steps[0].id, steps[0].label), (id, label));
                            assert_eq!((steps[0].start, steps[0].goal), (from, via));
                            assert_eq!((steps[1].start, steps[1].goal), (via, end));
                        }
                        None => {
                            let e = got.expect_err("not in the article").to_string();
                            assert!(e.contains(&format!("state {from}")), "{e}");
                            assert_eq!(l.state(), from, "a refusal changes nothing");
                            assert!(l.take_steps().is_empty());
                        }
                    }
                }
            }
            // The labels: as rclcpp names them; `shutdown` is the one available here.
            for label in ["configure", "cleanup", "activate", "deactivate", "shutdown"] {
                let mut l = at(p);
                let row = ARTICLE.iter().find(|r| r.0 == from && r.1 == label);
                match (l.begin(label), row) {
                    (Ok(_), Some(r)) => assert_eq!(l.in_progress().map(|e| e.id), Some(r.2)),
                    (Err(e), None) => {
                        let e = e.to_string();
                        assert!(e.contains(label) && e.contains(from.label()), "{e}");
                    }
                    (got, row) => panic!("{label} from {from}: {got:?}, article {row:?}"),
                }
            }
            // The available transitions are the article's rows from this state, in order.
            let avail: Vec<(u8, &str, State)> = at(p)
                .available_transitions()
                .iter()
                .map(|e| (e.id, e.label, e.goal))
                .collect();
            let want: Vec<(u8, &str, State)> = ARTICLE
                .iter()
                .filter(|r| r.0 == from)
                .map(|r| (r.2, r.1, r.3))
                .collect();
            assert_eq!(avail, want, "available from {from}");
        }
    }

    #[test]
    fn the_callback_of_each_transition() {
        let mut l = Lifecycle::new();
        assert_eq!(l.begin("configure"), Ok(Callback::Configure));
        l.finish(true);
        assert_eq!(l.begin(3), Ok(Callback::Activate));
        l.finish(true);
        assert_eq!(l.begin(4), Ok(Callback::Deactivate));
        l.finish(true);
        assert_eq!(l.begin(2), Ok(Callback::Cleanup));
        l.finish(true);
        assert_eq!(l.begin("shutdown"), Ok(Callback::Shutdown));
        assert_eq!(l.finish(true), Primary::Finalized);
    }

    #[test]
    fn failure_returns_to_the_start_state() {
        let mut l = Lifecycle::new();
        l.begin("configure").unwrap();
        assert_eq!(l.finish(false), Primary::Unconfigured);
        let steps = l.take_steps();
        assert_eq!(
            steps
                .iter()
                .map(|e| (e.id, e.start.id(), e.goal.id()))
                .collect::<Vec<_>>(),
            [(1, 1, 10), (11, 10, 1)]
        );
        let mut l = at(Primary::Active);
        l.begin("deactivate").unwrap();
        assert_eq!(l.finish(false), Primary::Active);
        assert_eq!(l.take_steps()[1].label, "transition_failure");
    }

    #[test]
    fn an_error_goes_through_error_processing() {
        let mut l = at(Primary::Inactive);
        l.begin("activate").unwrap();
        assert_eq!(l.error(true), Primary::Unconfigured);
        let steps: Vec<_> = l
            .take_steps()
            .iter()
            .map(|e| (e.id, e.start, e.goal))
            .collect();
        use State::*;
        assert_eq!(
            steps,
            [
                (3, Inactive, Activating),
                (32, Activating, ErrorProcessing),
                (60, ErrorProcessing, Unconfigured)
            ]
        );
        let mut l = at(Primary::Active);
        l.begin(7).unwrap();
        assert_eq!(l.error(false), Primary::Finalized);
        assert_eq!(l.take_steps().last().map(|e| e.id), Some(61));
    }

    #[test]
    fn finalized_accepts_nothing() {
        let mut l = at(Primary::Finalized);
        assert!(l.available_transitions().is_empty());
        for id in 0..=u8::MAX {
            let e = l.begin(id).unwrap_err().to_string();
            assert!(e.contains("finalized (4)") && e.contains("none"), "{e}");
        }
        for label in ["configure", "shutdown", "", "transition_success"] {
            assert!(l.begin(label).is_err());
        }
        assert_eq!(l.finish(true), Primary::Finalized, "nothing under way");
        assert!(l.take_steps().is_empty());
    }

    #[test]
    fn nothing_while_a_transition_is_in_progress() {
        let mut l = Lifecycle::new();
        l.begin("configure").unwrap();
        assert_eq!(l.state(), State::Configuring);
        assert_eq!(l.primary(), None);
        for r in [Request::Label("shutdown"), Request::Id(10), Request::Id(5)] {
            let e = l.begin(r).unwrap_err();
            assert!(matches!(e, Refused::InProgress { .. }), "{e}");
            let e = e.to_string();
            assert!(
                e.contains("`configure` is in progress") && e.contains("configuring (10)"),
                "{e}"
            );
        }
        // rcl lists the callback results as the transitions of a transition state.
        let ids: Vec<u8> = l.available_transitions().iter().map(|e| e.id).collect();
        assert_eq!(ids, [10, 11, 12]);
        assert_eq!(l.finish(true), Primary::Inactive);
    }

    #[test]
    fn a_label_takes_precedence_over_the_id() {
        assert_eq!(Request::of(3, ""), Request::Id(3));
        assert_eq!(Request::of(3, "configure"), Request::Label("configure"));
        let mut l = Lifecycle::new();
        assert_eq!(
            l.begin(Request::of(3, "configure")),
            Ok(Callback::Configure)
        );
        let mut l = Lifecycle::new();
        let e = l.begin(Request::of(1, "activate")).unwrap_err().to_string();
        assert_eq!(
            e,
            "transition `activate` is not available from state unconfigured (1); \
             available: `configure` (1), `shutdown` (5)"
        );
        let e = l.begin(3).unwrap_err().to_string();
        assert!(
            e.starts_with("transition `activate` (3) is not available"),
            "{e}"
        );
        let e = l.begin(99).unwrap_err().to_string();
        assert!(e.starts_with("transition id 99 is not available"), "{e}");
    }

    #[test]
    fn the_graph_and_the_states() {
        assert_eq!(transition_graph().len(), 25);
        assert_eq!(
            State::ALL.map(State::id),
            [0, 1, 2, 3, 4, 10, 11, 12, 13, 14, 15]
        );
        for s in State::ALL {
            assert_eq!(State::from_id(s.id()), Some(s));
        }
        assert_eq!(State::from_id(5), None);
        // Every edge out of a transition state is a callback result: success, failure, error.
        for s in [10u8, 11, 12, 13, 14, 15].map(|i| State::from_id(i).unwrap()) {
            let labels: Vec<&str> = transitions_from(s).map(|e| e.label).collect();
            assert_eq!(labels, [SUCCESS, FAILURE, ERROR], "{s}");
        }
        // Every edge of the article's table is in the graph.
        for (from, label, id, via, ok, failed) in ARTICLE {
            assert!(GRAPH.contains(&edge(id, label, from, via)));
            assert!(GRAPH
                .iter()
                .any(|e| e.start == via && e.goal == ok && e.label == SUCCESS));
            assert!(GRAPH
                .iter()
                .any(|e| e.start == via && e.goal == failed && e.label == FAILURE));
        }
    }
}
