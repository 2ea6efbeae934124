"""The types gearbox_monitor speaks, as rmw_cyclonedds names them, for the Cyclone DDS peers of the
tests (tests/net/peer.py, tests/interop/cyclone_secure_peer.py): IdlStruct classes whose fields follow
the `.msg` files of msg/msg/ (CDR is positional). `cyclonedds` is imported only when `types()` is
called, so that a peer can set CYCLONEDDS_URI first.
"""
from types import SimpleNamespace


def types():
    """Time, Header, Float64, Prediction and AlarmState."""
    from dataclasses import dataclass

    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.types import float64, int32, uint8, uint32, uint64

    @dataclass
    class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
        sec: int32
        nanosec: uint32

    @dataclass
    class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
        stamp: Time
        frame_id: str

    @dataclass
    class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
        data: float64

    @dataclass
    class Prediction(IdlStruct, typename="gearbox_monitor_msgs::msg::dds_::Prediction_"):
        header: Header
        shaft_speed: float64
        monitored_node: uint32
        direction: uint8
        mean: float64
        std: float64
        lower: float64
        upper: float64
        alarm_threshold: float64
        bounds_kind: uint8
        in_range: bool
        surrogate_id: uint64
        band_source: uint8
        calibration_id: uint64
        alarm_armed: bool
        channel: str
        order: float64
        quantity: uint8
        measurement_lower: float64
        measurement_upper: float64
        measurement_coverage: float64

    @dataclass
    class AlarmState(IdlStruct, typename="gearbox_monitor_msgs::msg::dds_::AlarmState_"):
        header: Header
        state: uint8
        asserted: bool
        latched: bool
        decision: uint8
        measured: float64
        lower: float64
        upper: float64
        threshold: float64
        residual: float64
        shaft_speed: float64
        surrogate_id: uint64
        calibration_id: uint64
        channel: str
        order: float64

    return SimpleNamespace(Time=Time, Header=Header, Float64=Float64, Prediction=Prediction,
                           AlarmState=AlarmState)
