"""ROS 2 message types as Cyclone DDS IDL structs, exactly as rclpy/rmw_cyclonedds put
them on the wire: DDS topic ``rt/<topic>``, type ``<pkg>::msg::dds_::<Type>_``, plain
CDR (XCDR1), ``@final`` (an ``@appendable`` type never matches the RustDDS reader, see
shared ROS2-NOTES), no ``@optional``. Field order follows the .msg files (custom ones:
msg/hybrid_smc_msgs/msg/).

The one copy of these types: the docker peer image carries this file (its build context
is docker/ alone) and the test peers import it through tests/python/ros_msgs.py.
"""
import dataclasses
from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct, make_idl_struct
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
    # measured normal force λ and its setpoint λd (N); named lambda / lambda_d before
    # hybrid_smc_msgs 0.2.0 (`lambda` is a Python keyword)
    force: float64 = 0.0
    force_setpoint: float64 = 0.0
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


def cyclone_layout(cls):
    """A service request or response type in the Fast DDS layout (bare, like the ones
    below) → the same DDS type with rmw_cyclonedds' header {uint64 client_guid; int64
    sequence_number} as leading members (the layout of the TriggerRequestCyclone /
    TriggerResponseCyclone pair above)."""
    fields = {"client_guid": uint64, "sequence_number": int64}
    fields.update({f.name: f.type for f in dataclasses.fields(cls)})
    new = make_idl_struct(cls.__name__ + "Cyclone", cls.__idl_typename__, fields, dataclassify=False)
    new.client_guid = 0
    new.sequence_number = 0
    for f in dataclasses.fields(cls):
        setattr(new, f.name, field(default=f.default, default_factory=f.default_factory))
    return final(dataclass(new))


# rcl_interfaces (the nodes' parameter services ~/get_parameters, ~/get_parameter_types,
# ~/set_parameters, ~/set_parameters_atomically, ~/list_parameters, ~/describe_parameters),
# field order as in rcl_interfaces/msg/*.msg and srv/*.srv. Bounded sequences (<=1) are
# plain sequences here: the same bytes in XCDR1.
@final
@dataclass
class ParameterValue(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: uint8 = 0  # ParameterType: 0 not set, 1 bool, 2 integer, 3 double, 4 string, 8 double[], 9 string[]
    bool_value: bool = False
    integer_value: int64 = 0
    double_value: float64 = 0.0
    string_value: str = ""
    byte_array_value: sequence[uint8] = field(default_factory=list)
    bool_array_value: sequence[bool] = field(default_factory=list)
    integer_array_value: sequence[int64] = field(default_factory=list)
    double_array_value: sequence[float64] = field(default_factory=list)
    string_array_value: sequence[str] = field(default_factory=list)


@final
@dataclass
class Parameter(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str = ""
    value: ParameterValue = field(default_factory=ParameterValue)


@final
@dataclass
class SetParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool = False
    reason: str = ""


@final
@dataclass
class FloatingPointRange(IdlStruct, typename="rcl_interfaces::msg::dds_::FloatingPointRange_"):
    from_value: float64 = 0.0
    to_value: float64 = 0.0
    step: float64 = 0.0


@final
@dataclass
class IntegerRange(IdlStruct, typename="rcl_interfaces::msg::dds_::IntegerRange_"):
    from_value: int64 = 0
    to_value: int64 = 0
    step: uint64 = 0


@final
@dataclass
class ParameterDescriptor(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterDescriptor_"):
    name: str = ""
    type: uint8 = 0
    description: str = ""
    additional_constraints: str = ""
    read_only: bool = False
    dynamic_typing: bool = False
    floating_point_range: sequence[FloatingPointRange] = field(default_factory=list)
    integer_range: sequence[IntegerRange] = field(default_factory=list)


@final
@dataclass
class ListParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::ListParametersResult_"):
    names: sequence[str] = field(default_factory=list)
    prefixes: sequence[str] = field(default_factory=list)


@final
@dataclass
class GetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    names: sequence[str] = field(default_factory=list)


@final
@dataclass
class GetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"):
    values: sequence[ParameterValue] = field(default_factory=list)


@final
@dataclass
class GetParameterTypesRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameterTypes_Request_"):
    names: sequence[str] = field(default_factory=list)


@final
@dataclass
class GetParameterTypesResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameterTypes_Response_"):
    types: sequence[uint8] = field(default_factory=list)


@final
@dataclass
class SetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    parameters: sequence[Parameter] = field(default_factory=list)


@final
@dataclass
class SetParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"):
    results: sequence[SetParametersResult] = field(default_factory=list)


@final
@dataclass
class SetParametersAtomicallyRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParametersAtomically_Request_"):
    parameters: sequence[Parameter] = field(default_factory=list)


@final
@dataclass
class SetParametersAtomicallyResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParametersAtomically_Response_"):
    result: SetParametersResult = field(default_factory=SetParametersResult)


@final
@dataclass
class ListParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Request_"):
    prefixes: sequence[str] = field(default_factory=list)
    depth: uint64 = 0


@final
@dataclass
class ListParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::ListParameters_Response_"):
    result: ListParametersResult = field(default_factory=ListParametersResult)


@final
@dataclass
class DescribeParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::DescribeParameters_Request_"):
    names: sequence[str] = field(default_factory=list)


@final
@dataclass
class DescribeParametersResponse(IdlStruct, typename="rcl_interfaces::srv::dds_::DescribeParameters_Response_"):
    descriptors: sequence[ParameterDescriptor] = field(default_factory=list)


@final
@dataclass
class ParameterEvent(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterEvent_"):
    stamp: Time = field(default_factory=Time)
    node: str = ""
    new_parameters: sequence[Parameter] = field(default_factory=list)
    changed_parameters: sequence[Parameter] = field(default_factory=list)
    deleted_parameters: sequence[Parameter] = field(default_factory=list)


# service name → (request, response) in the Fast DDS layout; cyclone_layout() of each for
# rmw_cyclonedds'
PARAMETER_SERVICES = {
    "get_parameters": (GetParametersRequest, GetParametersResponse),
    "get_parameter_types": (GetParameterTypesRequest, GetParameterTypesResponse),
    "set_parameters": (SetParametersRequest, SetParametersResponse),
    "set_parameters_atomically": (SetParametersAtomicallyRequest, SetParametersAtomicallyResponse),
    "list_parameters": (ListParametersRequest, ListParametersResponse),
    "describe_parameters": (DescribeParametersRequest, DescribeParametersResponse),
}


# ControllerState.phase (msg/hybrid_smc_msgs/msg/ControllerState.msg). Peers go by phase_name so
# that a renumbering does not silently change their meaning.
PHASE_NAMES = {0: "waiting", 1: "reaching", 2: "sliding", 3: "stale"}
RUNNING_PHASES = ("reaching", "sliding", "running")
