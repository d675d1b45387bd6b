"""ROS 2 message types as Cyclone DDS IDL structs, exactly as rclpy/rmw_cyclonedds put
them on the wire: DDS topic ``rt/<topic>``, type ``<pkg>::msg::dds_::<Type>_``, plain
CDR (XCDR1), ``@final`` (an ``@appendable`` type never matches the RustDDS reader, see
shared ROS2-NOTES), no ``@optional``. Field order follows the .msg files (custom ones:
msg/hybrid_smc_msgs/msg/).

The one copy of these types: the docker peer image carries this file (its build context
is docker/ alone) and the test peers import it through tests/python/ros_msgs.py.
"""
from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float64, int32, int64, sequence, uint8, uint32, uint64


@final
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@final
@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@final
@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    data: float64 = 0.0


@final
@dataclass
class Empty(IdlStruct, typename="std_msgs::msg::dds_::Empty_"):
    structure_needs_at_least_one_member: uint8 = 0


@final
@dataclass
class MultiArrayDimension(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    label: str = ""
    size: uint32 = 0
    stride: uint32 = 0


@final
@dataclass
class MultiArrayLayout(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    dim: sequence[MultiArrayDimension] = field(default_factory=list)
    data_offset: uint32 = 0


@final
@dataclass
class Float64MultiArray(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):
    layout: MultiArrayLayout = field(default_factory=MultiArrayLayout)
    data: sequence[float64] = field(default_factory=list)


@final
@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header = field(default_factory=Header)
    name: sequence[str] = field(default_factory=list)
    position: sequence[float64] = field(default_factory=list)
    velocity: sequence[float64] = field(default_factory=list)
    effort: sequence[float64] = field(default_factory=list)


@final
@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@final
@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@final
@dataclass
class Wrench(IdlStruct, typename="geometry_msgs::msg::dds_::Wrench_"):
    force: Vector3 = field(default_factory=Vector3)
    torque: Vector3 = field(default_factory=Vector3)


@final
@dataclass
class WrenchStamped(IdlStruct, typename="geometry_msgs::msg::dds_::WrenchStamped_"):
    header: Header = field(default_factory=Header)
    wrench: Wrench = field(default_factory=Wrench)


@final
@dataclass
class PointStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PointStamped_"):
    header: Header = field(default_factory=Header)
    point: Point = field(default_factory=Point)


@final
@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time = field(default_factory=Time)


@final
@dataclass
class KeyValue(IdlStruct, typename="diagnostic_msgs::msg::dds_::KeyValue_"):
    key: str = ""
    value: str = ""


@final
@dataclass
class DiagnosticStatus(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticStatus_"):
    level: uint8 = 0
    name: str = ""
    message: str = ""
    hardware_id: str = ""
    values: sequence[KeyValue] = field(default_factory=list)


@final
@dataclass
class DiagnosticArray(IdlStruct, typename="diagnostic_msgs::msg::dds_::DiagnosticArray_"):
    header: Header = field(default_factory=Header)
    status: sequence[DiagnosticStatus] = field(default_factory=list)


@final
@dataclass
class HybridSetpoint(IdlStruct, typename="hybrid_smc_msgs::msg::dds_::HybridSetpoint_"):
    header: Header = field(default_factory=Header)
    position: Point = field(default_factory=Point)
    force: float64 = 0.0
    ramp_time: float64 = 0.0


@final
@dataclass
class ControllerState(IdlStruct, typename="hybrid_smc_msgs::msg::dds_::ControllerState_"):
    header: Header = field(default_factory=Header)
    phase: uint8 = 0
    phase_name: str = ""
    s1: sequence[float64] = field(default_factory=list)
    s2: float64 = 0.0
    # `lambda` is a Python keyword: the IDL member is named lambda_ here, which changes
    # nothing on the wire (CDR carries no member names for @final types).
    lambda_: float64 = 0.0
    lambda_d: float64 = 0.0
    tau: sequence[float64] = field(default_factory=list)
    tau_dot: sequence[float64] = field(default_factory=list)
    q: sequence[float64] = field(default_factory=list)
    q1d: sequence[float64] = field(default_factory=list)
    tool_position: Point = field(default_factory=Point)
    position_setpoint: Point = field(default_factory=Point)
    gain_condition_names: sequence[str] = field(default_factory=list)
    gain_conditions_ok: sequence[bool] = field(default_factory=list)
    period_error: float64 = 0.0
    compute_time: float64 = 0.0
    measurement_age: float64 = 0.0
    overruns: uint64 = 0
    rejected_inputs: uint64 = 0
    steps: uint64 = 0


# std_srvs/srv/Trigger (the nodes' ~/reset and ~/rearm) in the two ROS 2 service request
# layouts. Both use DDS topics rq/<service>Request and rr/<service>Reply with these type names:
# - Fast DDS layout (rmw_fastrtps, rmw_connextdds, ros2-client Enhanced, `hybrid-smc call`):
#   the bare request / response; the call's id travels as the DDS sample identity and comes
#   back as the reply's related_sample_identity inline QoS (cyclonedds-python cannot set or
#   read it, so a Python client in this layout cannot tell its reply from another's);
# - rmw_cyclonedds layout: rmw_cyclonedds' cdds_request_header_t {uint64 guid; int64 seq} as
#   the leading members (guid = the instance handle of the client's request writer, seq
#   counts its calls from 1); the server echoes both in the reply and the client keeps the
#   replies carrying its own guid.
@final
@dataclass
class TriggerRequest(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Request_"):
    structure_needs_at_least_one_member: uint8 = 0


@final
@dataclass
class TriggerResponse(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Response_"):
    success: bool = False
    message: str = ""


@final
@dataclass
class TriggerRequestCyclone(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Request_"):
    client_guid: uint64 = 0
    sequence_number: int64 = 0
    structure_needs_at_least_one_member: uint8 = 0


@final
@dataclass
class TriggerResponseCyclone(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Response_"):
    client_guid: uint64 = 0
    sequence_number: int64 = 0
    success: bool = False
    message: str = ""


# ControllerState.phase (msg/hybrid_smc_msgs/msg/ControllerState.msg). Peers go by phase_name so
# that a renumbering does not silently change their meaning.
PHASE_NAMES = {0: "waiting", 1: "reaching", 2: "sliding", 3: "stale"}
RUNNING_PHASES = ("reaching", "sliding", "running")
