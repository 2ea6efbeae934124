//! The node's services answer a caller whose reply reader the node discovers late. A client may call
//! as soon as it has discovered the server (rclpy's `wait_for_service` looks from the client's side
//! only), before the server has discovered the client's reply reader; the reply topic is volatile,
//! so an answer written then was lost and the caller waited for ever: rclpy's first
//! `get_available_states` after `wait_for_service` timed out in CI this way. `#[ignore]`d: it
//! starts DDS (tests/interop/node.sh).

use super::*;
use gearbox_monitor::msgs::{TriggerRequest, TriggerResponse};
use ros2_client::dds::rustdds::{
    self, policy::Reliability, rpc::SampleIdentity, QosPolicyBuilder, RTPSEntity, SequenceNumber,
    TopicKind, WriteOptionsBuilder,
};

/// A raw DDS caller of `~/acknowledge` that creates its reply reader only 0.5 s after its request
/// went out, so the node's answer is due before the node can have matched that reader. The node
/// holds the answer until the reader is matched (docs/design.md, "Services") and it arrives.
#[test]
#[ignore = "starts DDS: run tests/interop/node.sh (inside unshare --net)"]
fn a_service_answers_a_caller_whose_reply_reader_it_discovers_late() {
    let domain = 96;
    let _node = NodeUnderTest::start(domain, fast_settings(), builder(0));
    let (ctx, _peer) = peer_node(domain, "late_reply_reader");
    let dp = ctx.domain_participant();
    let qos = QosPolicyBuilder::new()
        .reliability(Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_millis(100),
        })
        .history(rustdds::policy::History::KeepLast { depth: 10 })
        .build();
    let topic = |name: &str, ty: &str| {
        dp.create_topic(name.into(), ty.into(), &qos, TopicKind::NoKey)
            .unwrap()
    };
    let rq = topic(
        "rq/gearbox_monitor/acknowledgeRequest",
        "std_srvs::srv::dds_::Trigger_Request_",
    );
    let rr = topic(
        "rr/gearbox_monitor/acknowledgeReply",
        "std_srvs::srv::dds_::Trigger_Response_",
    );
    let publisher = dp.create_publisher(&qos).unwrap();
    let writer = publisher
        .create_datawriter_no_key_cdr::<TriggerRequest>(&rq, Some(qos.clone()))
        .unwrap();
    let t0 = Instant::now();
    while writer.matched_readers().is_empty() && t0.elapsed() < T {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        !writer.matched_readers().is_empty(),
        "the node's request reader"
    );
    let request_id = SampleIdentity {
        writer_guid: writer.guid(),
        sequence_number: SequenceNumber::from(1),
    };
    let opts = WriteOptionsBuilder::new()
        .related_sample_identity(request_id)
        .build();
    let request = TriggerRequest {
        structure_needs_at_least_one_member: 0,
    };
    writer.write_with_options(request, opts).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let subscriber = dp.create_subscriber(&qos).unwrap();
    let mut reader = subscriber
        .create_datareader_no_key_cdr::<TriggerResponse>(&rr, Some(qos.clone()))
        .unwrap();
    let t0 = Instant::now();
    let mut answer = None;
    while answer.is_none() && t0.elapsed() < Duration::from_secs(5) {
        if let Ok(Some(s)) = reader.take_next_sample() {
            answer = Some(s.into_value());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let answer = answer.expect("no answer to a caller whose reply reader came 0.5 s late");
    assert!(answer.success, "{}", answer.message);
}
