//! One ROS 2 service whose calls the event loop answers: the parameter services (`params.rs`), the
//! lifecycle services (`lifecycle.rs`) and the `std_srvs/Trigger` services (`trigger.rs`) are
//! all served this way. A task takes each request off the server, hands it to the loop with a
//! one-shot way back, and sends the loop's answer to the caller. The loop owns every decision; a
//! service task only carries messages.

use std::time::Duration;

use futures::StreamExt;
use ros2_client::{Message, Name, Node, RmwRequestId, Server, ServiceMapping, ServiceTypeName};
use tokio::sync::{mpsc, oneshot};

/// The longest a response waits for the caller's reply reader to be matched [s].
const MATCH_WAIT: Duration = Duration::from_secs(2);

/// Serves `name` (a full service name) of type `ty` on `node`. Each request goes to the event
/// loop through `tx` as `to_loop(request, reply)`. When the loop is gone (it stopped, or dropped
/// the reply), the caller gets `fallback()` if there is one, otherwise no answer at all, which is
/// what rclpy's parameter clients expect of a node shutting down. An error names the service.
pub fn forward_service<Req, Resp, E>(
    node: &mut Node,
    name: &str,
    ty: ServiceTypeName,
    tx: mpsc::UnboundedSender<E>,
    to_loop: impl Fn(Req, oneshot::Sender<Resp>) -> E + 'static,
    fallback: Option<fn() -> Resp>,
) -> Result<tokio::task::JoinHandle<()>, String>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
    E: Send + 'static,
{
    let qos = crate::host::qos::reliable_qos(10);
    let n = Name::parse(name).map_err(|e| format!("service name {name}: {e:?}"))?;
    let server = node
        .create_server::<Req, Resp>(ServiceMapping::Enhanced, &n, &ty, qos.clone(), qos)
        .map_err(|e| format!("service {name}: {e:?}"))?;
    Ok(tokio::task::spawn_local(async move {
        let mut requests = std::pin::pin!(server.receive_request_stream());
        while let Some(r) = requests.next().await {
            let Ok((id, req)) = r else { continue };
            let (reply, answer) = oneshot::channel();
            let sent = tx.send(to_loop(req, reply)).is_ok();
            let resp = if sent { answer.await.ok() } else { None };
            if let Some(resp) = resp.or_else(|| fallback.map(|f| f())) {
                respond(&server, id, resp).await;
            }
            if !sent {
                break;
            }
        }
    }))
}

/// Sends `resp` to the caller of request `id` once the server's response writer is matched
/// with the caller's reply reader, or after [`MATCH_WAIT`]. A client may call as soon as it has
/// discovered the server, before the server has discovered the client; the response topic is
/// volatile, so an answer written then never reaches it and the client waits for ever (an rclpy
/// `get_available_states` timed out this way in CI). Fast DDS's rmw waits the same way
/// (docs/design.md, "Services").
pub async fn respond<Req, Resp>(server: &Server<Req, Resp>, id: RmwRequestId, resp: Resp)
where
    Req: Message + 'static,
    Resp: Message + 'static,
{
    let t0 = tokio::time::Instant::now();
    while !server.requester_matched(&id) && t0.elapsed() < MATCH_WAIT {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let _ = server.async_send_response(id, resp).await;
}
