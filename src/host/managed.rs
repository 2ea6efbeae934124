//! The managed (lifecycle) node, as rclcpp_lifecycle nodes behave: it appears Unconfigured with
//! its parameter and lifecycle services (`lifecycle_msgs`), and a lifecycle manager or
//! `ros2 lifecycle set` drives it:
//!
//! | transition | what the node does |
//! |---|---|
//! | configure | builds the surrogate(s) and creates its topics and services → Inactive |
//! | activate | takes samples and publishes predictions and alarms → Active |
//! | deactivate | ignores samples (counted in `/diagnostics`), publishes nothing but diagnostics → Inactive |
//! | cleanup | drops the surrogate, topics and services → Unconfigured |
//! | shutdown | from any state: the node ends → Finalized |
//!
//! A configure that fails (a surrogate that does not build) returns to Unconfigured with
//! `success: false`, as an rclcpp callback returning FAILURE; the reason goes to the log. The
//! state machine is `src/node/lifecycle.rs`, the services `src/host/lifecycle.rs`; every
//! step is published on `~/transition_event`. Parameters set while Unconfigured apply at the next
//! configure.

use std::future::Future;

use tokio::sync::mpsc;

use crate::host::dds::{context_with_types, stamp_now, NodeError};
use crate::host::event::Event;
use crate::host::event_loop::{EventLoop, Exit};
use crate::host::lifecycle::{
    answer_query, serve_lifecycle, stamp_ns, ChangeRequest, LifecyclePublisher, LifecycleRequest,
};
use crate::host::setup::{build_core, make_node, unlist_beyond, wire};
use crate::host::start::Start;
use crate::node::lifecycle::{Callback, Lifecycle};
use crate::ros_args::LogLevel;

/// Runs a managed node until its `shutdown` transition or `shutdown` resolves.
pub(crate) async fn run_managed(
    start: Start,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    let (tx, mut rx) = mpsc::unbounded_channel::<Event>();
    let (ltx, mut lrx) = mpsc::unbounded_channel::<LifecycleRequest>();
    let l = &start.launch;
    let (ctx, types) = context_with_types(&l.env, &start.security)?;
    let (mut node, shared) = make_node(&ctx, &types, &l.names, &l.settings, l.log, &tx)?;
    let fqn = l.names.fqn();
    let events = serve_lifecycle(&mut node, &fqn, ltx, |r| r).map_err(NodeError::Dds)?;
    let qos_watch = crate::host::setup::watch_qos(ctx.domain_participant(), tx.clone());
    let log = crate::host::logger::NodeLog::new(
        l.log.level,
        &fqn,
        l.log.rosout.then(|| node.logging_handle()),
        l.log.stderr,
    );
    log.log(
        LogLevel::Info,
        stamp_now(),
        "managed node: Unconfigured, waiting for configure",
    );
    let mut lc = Lifecycle::new();
    let mut shutdown = std::pin::pin!(shutdown);
    let mut start = start;
    'unconfigured: loop {
        // Unconfigured: answer queries and parameter calls until configure or shutdown.
        let configure = loop {
            tokio::select! {
                _ = &mut shutdown => break 'unconfigured,
                req = lrx.recv() => {
                    let Some(req) = req else { break 'unconfigured };
                    let Some(c) = answer_query(&lc, req) else { continue };
                    match lc.begin(c.request()) {
                        Err(why) => {
                            log.log(LogLevel::Warn, stamp_now(), &why.to_string());
                            c.respond(false);
                        }
                        Ok(Callback::Configure) => break c,
                        Ok(Callback::Shutdown) => {
                            finish(&mut lc, &events, c, true).await;
                            break 'unconfigured;
                        }
                        Ok(_) => finish(&mut lc, &events, c, false).await,
                    }
                }
                ev = rx.recv() => {
                    if let Some(Event::Params(req)) = ev {
                        let settings = shared.lock().unwrap_or_else(|e| e.into_inner()).clone();
                        for (name, v) in crate::host::params::answer(&node, &settings, req) {
                            let mut s = shared.lock().unwrap_or_else(|e| e.into_inner());
                            let _ = s.apply_param(&name, &v);
                        }
                    }
                }
            }
        };
        // Configuring: the settings of now (parameters set meanwhile included). Its
        // `ready in` counts from here.
        let configuring = std::time::Instant::now();
        start.launch.settings = shared.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let built = {
            let (p, b, s, c, txc) = (
                start.pool.clone(),
                start.builder.clone(),
                start.launch.settings.clone(),
                start.launch.calibration,
                tx.clone(),
            );
            tokio::task::spawn_blocking(move || build_core(&p, &b, &s, &c, &txc)).await
        };
        let core = match built
            .map_err(|e| NodeError::Surrogate(format!("the build thread: {e}")))
            .and_then(|r| r)
        {
            Ok(core) => core,
            Err(e) => {
                log.log(
                    LogLevel::Error,
                    stamp_now(),
                    &format!("configure failed: {e}"),
                );
                finish(&mut lc, &events, configure, false).await;
                continue;
            }
        };
        let unconfigured = node.entity_gids();
        let wiring = match wire(&start, &mut node, &tx) {
            Ok(w) => w,
            Err(e) => {
                log.log(
                    LogLevel::Error,
                    stamp_now(),
                    &format!("configure failed: {e}"),
                );
                unlist_beyond(&mut node, &unconfigured);
                finish(&mut lc, &events, configure, false).await;
                continue;
            }
        };
        finish(&mut lc, &events, configure, true).await;
        let (clock, journal) = (start.clock.clone(), start.journal.take());
        let next = Start {
            launch: start.launch.clone(),
            builder: start.builder.clone(),
            started: configuring,
            t0: start.t0,
            clock,
            journal,
            recovered: start.recovered.take(),
            security: start.security.clone(),
            pool: start.pool.clone(),
        };
        let mut el = EventLoop::assemble(node, core, wiring, next, true);
        el.start().await;
        // Inactive or Active until cleanup or shutdown.
        let cleaned = loop {
            match el.serve(&mut rx, &mut shutdown, Some(&mut lrx)).await {
                Exit::Stop => break false,
                Exit::Lifecycle(req) => {
                    let Some(c) = answer_query(&lc, req) else {
                        continue;
                    };
                    match lc.begin(c.request()) {
                        Err(why) => {
                            el.info(&why.to_string());
                            c.respond(false);
                        }
                        Ok(Callback::Activate) => {
                            el.active = true;
                            el.info("activated: taking samples and publishing");
                            finish(&mut lc, &events, c, true).await;
                        }
                        Ok(Callback::Deactivate) => {
                            el.active = false;
                            el.info("deactivated: samples are ignored until activated");
                            finish(&mut lc, &events, c, true).await;
                        }
                        Ok(Callback::Cleanup) => {
                            el.info("cleaned up: surrogate, topics and services dropped");
                            finish(&mut lc, &events, c, true).await;
                            break true;
                        }
                        Ok(Callback::Shutdown) => {
                            el.info("shutting down (lifecycle)");
                            finish(&mut lc, &events, c, true).await;
                            break false;
                        }
                        Ok(Callback::Configure) => finish(&mut lc, &events, c, false).await,
                    }
                }
            }
        };
        let (n, clock, journal) = el.into_parts();
        node = n;
        // Cleaned up or shutting down: what configure made leaves the ROS graph too.
        unlist_beyond(&mut node, &unconfigured);
        start.clock = clock;
        start.journal = journal;
        if !cleaned {
            break 'unconfigured;
        }
    }
    // The answer to a `shutdown` call is on its way in the service's task: let it go out before
    // the node's tasks end with it.
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    qos_watch.abort();
    drop(ctx);
    Ok(())
}

/// Ends the transition in progress (`ok`: its callback succeeded), publishes its steps on
/// `~/transition_event` and answers the caller.
async fn finish(lc: &mut Lifecycle, events: &LifecyclePublisher, c: ChangeRequest, ok: bool) {
    lc.finish(ok);
    let _ = events
        .publish_steps(&lc.take_steps(), stamp_ns(stamp_now()))
        .await;
    c.respond(ok);
}
