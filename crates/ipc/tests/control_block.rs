//! The control service of a block of sensors over real iceoryx2 shared memory: the world's
//! subscriber knows each sample's port and binds a port to the sensor it first greeted as, so
//! no port can speak for a sensor another port greeted as.

use flock_ipc::{
    control_block, run_node, ControlPublisher, ControlSample, ControlSender, ControlSubscriber, InboxFaultSample,
    PortError, ServiceNames, CONTROL_BLOCK,
};
use flock_proto::{AgentId, Control, TrafficTally};
use flock_testkit::RunGuard;

fn control(tick: u64, id: u32) -> ControlSample {
    let none = TrafficTally::default();
    ControlSample::new(tick, AgentId(id), &Control::default(), &none, InboxFaultSample::default(), false)
}

/// Sends `sample` on `port` and returns who the subscriber says sent it.
fn sent_by(port: &ControlPublisher, world: &mut ControlSubscriber, sample: ControlSample) -> ControlSender {
    port.send(sample).expect("send");
    let (sender, got) = world.receive().expect("receive").expect("a sample");
    assert_eq!(got, sample);
    assert!(world.receive().expect("receive").is_none(), "one sample sent, one received");
    sender
}

#[test]
fn a_port_speaks_only_for_the_sensor_it_greeted_as_first() {
    let run = RunGuard::new("ctlblk");
    let names = ServiceNames::new(run.id.clone());
    let node = run_node("world", &run.id).expect("node");
    let name = names.control(AgentId(3));
    assert_eq!(name, names.control(AgentId(5)), "sensors 3 and 5 share block 0");
    let mut world = ControlSubscriber::create(&node, &name, control_block(AgentId(3))).expect("subscriber");
    let (three, other, fresh) = (
        ControlPublisher::create(&node, &name).expect("publisher"),
        ControlPublisher::create(&node, &name).expect("publisher"),
        ControlPublisher::create(&node, &name).expect("publisher"),
    );

    // Before its greeting a port is nobody's; its greeting binds it.
    assert_eq!(sent_by(&three, &mut world, control(0, 3)), ControlSender::Unknown);
    assert_eq!(sent_by(&three, &mut world, ControlSample::hello(AgentId(3))), ControlSender::Sensor(AgentId(3)));
    assert_eq!(sent_by(&three, &mut world, control(0, 3)), ControlSender::Sensor(AgentId(3)));

    // Another port cannot greet as sensor 3, nor as a sensor of another block.
    assert_eq!(sent_by(&other, &mut world, ControlSample::hello(AgentId(3))), ControlSender::Unknown);
    assert_eq!(sent_by(&other, &mut world, control(0, 3)), ControlSender::Unknown);
    let elsewhere = CONTROL_BLOCK as u32 + 4;
    assert_eq!(sent_by(&other, &mut world, ControlSample::hello(AgentId(elsewhere))), ControlSender::Unknown);

    // Greeting as a free sensor of the block binds it to that one: what it says of sensor 3
    // is then sensor 5's sample (which the world rejects as naming another sensor).
    assert_eq!(sent_by(&other, &mut world, ControlSample::hello(AgentId(5))), ControlSender::Sensor(AgentId(5)));
    let forged = control(0, 3);
    assert_eq!(sent_by(&other, &mut world, forged), ControlSender::Sensor(AgentId(5)));
    assert!(forged.check(AgentId(5)).is_err());

    // A restart frees sensor 3 for a fresh port; its old port is nobody's then.
    world.forget(AgentId(3));
    assert_eq!(sent_by(&fresh, &mut world, ControlSample::hello(AgentId(3))), ControlSender::Sensor(AgentId(3)));
    assert_eq!(sent_by(&three, &mut world, control(1, 3)), ControlSender::Unknown);
    assert_eq!(sent_by(&fresh, &mut world, control(1, 3)), ControlSender::Sensor(AgentId(3)));
    assert_eq!(world.from_unknown_ports(), 5, "every sample of no sensor is counted");
}

#[test]
fn a_block_takes_one_publisher_per_sensor_and_no_more() {
    let run = RunGuard::new("ctlfull");
    let names = ServiceNames::new(run.id.clone());
    let node = run_node("world", &run.id).expect("node");
    let name = names.control_block(1);
    let _world = ControlSubscriber::create(&node, &name, 1).expect("subscriber");
    let ports: Vec<ControlPublisher> =
        (0..CONTROL_BLOCK).map(|_| ControlPublisher::create(&node, &name).expect("publisher")).collect();
    assert_eq!(ports.len(), CONTROL_BLOCK);
    match ControlPublisher::create(&node, &name) {
        // Every slot is this process's own, so no outsider is named.
        Err(PortError::Port { name: full, .. }) => assert_eq!(full, name),
        other => panic!("expected the block to be full, got {other:?}"),
    }
}
