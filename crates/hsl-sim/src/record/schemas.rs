//! The ROS 2 message definitions (`ros2msg`) of the recorded types and their nested types.

/// The message types the recorder writes, and their nested types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum MessageType {
    /// builtin_interfaces/msg/Time
    Time,
    /// std_msgs/msg/Header
    Header,
    /// std_msgs/msg/String
    String,
    /// std_msgs/msg/MultiArrayDimension
    MultiArrayDimension,
    /// std_msgs/msg/MultiArrayLayout
    MultiArrayLayout,
    /// std_msgs/msg/UInt16MultiArray
    UInt16MultiArray,
    /// geometry_msgs/msg/Vector3
    Vector3,
    /// geometry_msgs/msg/Quaternion
    Quaternion,
    /// geometry_msgs/msg/Wrench
    Wrench,
    /// geometry_msgs/msg/WrenchStamped
    WrenchStamped,
    /// geometry_msgs/msg/Transform
    Transform,
    /// geometry_msgs/msg/TransformStamped
    TransformStamped,
    /// sensor_msgs/msg/JointState
    JointState,
    /// sensor_msgs/msg/Imu
    Imu,
    /// tf2_msgs/msg/TFMessage
    TfMessage,
    /// rosgraph_msgs/msg/Clock
    Clock,
    /// geometry_msgs/msg/Point
    Point,
    /// geometry_msgs/msg/PointStamped
    PointStamped,
    /// diagnostic_msgs/msg/KeyValue
    KeyValue,
    /// diagnostic_msgs/msg/DiagnosticStatus
    DiagnosticStatus,
    /// diagnostic_msgs/msg/DiagnosticArray
    DiagnosticArray,
    /// geometry_msgs/msg/Pose
    Pose,
    /// geometry_msgs/msg/PoseWithCovariance
    PoseWithCovariance,
    /// geometry_msgs/msg/Twist
    Twist,
    /// geometry_msgs/msg/TwistWithCovariance
    TwistWithCovariance,
    /// nav_msgs/msg/Odometry
    Odometry,
}

impl MessageType {
    /// (package, type name).
    fn parts(self) -> (&'static str, &'static str) {
        match self {
            MessageType::Time => ("builtin_interfaces", "Time"),
            MessageType::Header => ("std_msgs", "Header"),
            MessageType::String => ("std_msgs", "String"),
            MessageType::MultiArrayDimension => ("std_msgs", "MultiArrayDimension"),
            MessageType::MultiArrayLayout => ("std_msgs", "MultiArrayLayout"),
            MessageType::UInt16MultiArray => ("std_msgs", "UInt16MultiArray"),
            MessageType::Vector3 => ("geometry_msgs", "Vector3"),
            MessageType::Quaternion => ("geometry_msgs", "Quaternion"),
            MessageType::Wrench => ("geometry_msgs", "Wrench"),
            MessageType::WrenchStamped => ("geometry_msgs", "WrenchStamped"),
            MessageType::Transform => ("geometry_msgs", "Transform"),
            MessageType::TransformStamped => ("geometry_msgs", "TransformStamped"),
            MessageType::JointState => ("sensor_msgs", "JointState"),
            MessageType::Imu => ("sensor_msgs", "Imu"),
            MessageType::TfMessage => ("tf2_msgs", "TFMessage"),
            MessageType::Clock => ("rosgraph_msgs", "Clock"),
            MessageType::Point => ("geometry_msgs", "Point"),
            MessageType::PointStamped => ("geometry_msgs", "PointStamped"),
            MessageType::KeyValue => ("diagnostic_msgs", "KeyValue"),
            MessageType::DiagnosticStatus => ("diagnostic_msgs", "DiagnosticStatus"),
            MessageType::DiagnosticArray => ("diagnostic_msgs", "DiagnosticArray"),
            MessageType::Pose => ("geometry_msgs", "Pose"),
            MessageType::PoseWithCovariance => ("geometry_msgs", "PoseWithCovariance"),
            MessageType::Twist => ("geometry_msgs", "Twist"),
            MessageType::TwistWithCovariance => ("geometry_msgs", "TwistWithCovariance"),
            MessageType::Odometry => ("nav_msgs", "Odometry"),
        }
    }

    /// The ROS 2 type name as the schema name, e.g. `sensor_msgs/msg/JointState`.
    pub fn schema_name(self) -> String {
        let (p, t) = self.parts();
        format!("{p}/msg/{t}")
    }

    /// The name used after `MSG:` in a definition, e.g. `sensor_msgs/JointState`.
    pub fn msg_name(self) -> String {
        let (p, t) = self.parts();
        format!("{p}/{t}")
    }

    /// The type's own `.msg` text (fields with fully qualified nested types).
    fn own_definition(self) -> &'static str {
        match self {
            MessageType::Time => "int32 sec\nuint32 nanosec\n",
            MessageType::Header => "builtin_interfaces/Time stamp\nstring frame_id\n",
            MessageType::String => "string data\n",
            MessageType::MultiArrayDimension => "string label\nuint32 size\nuint32 stride\n",
            MessageType::MultiArrayLayout => {
                "std_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n"
            }
            MessageType::UInt16MultiArray => "std_msgs/MultiArrayLayout layout\nuint16[] data\n",
            MessageType::Vector3 => "float64 x\nfloat64 y\nfloat64 z\n",
            MessageType::Quaternion => "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
            MessageType::Wrench => "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
            MessageType::WrenchStamped => "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
            MessageType::Transform => {
                "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"
            }
            MessageType::TransformStamped => {
                "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"
            }
            MessageType::JointState => {
                "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
            }
            MessageType::Imu => concat!(
                "std_msgs/Header header\n",
                "geometry_msgs/Quaternion orientation\n",
                "float64[9] orientation_covariance\n",
                "geometry_msgs/Vector3 angular_velocity\n",
                "float64[9] angular_velocity_covariance\n",
                "geometry_msgs/Vector3 linear_acceleration\n",
                "float64[9] linear_acceleration_covariance\n"
            ),
            MessageType::TfMessage => "geometry_msgs/TransformStamped[] transforms\n",
            MessageType::Clock => "builtin_interfaces/Time clock\n",
            MessageType::Point => "float64 x\nfloat64 y\nfloat64 z\n",
            MessageType::PointStamped => "std_msgs/Header header\ngeometry_msgs/Point point\n",
            MessageType::KeyValue => "string key\nstring value\n",
            MessageType::DiagnosticStatus => concat!(
                "byte OK=0\n",
                "byte WARN=1\n",
                "byte ERROR=2\n",
                "byte STALE=3\n",
                "byte level\n",
                "string name\n",
                "string message\n",
                "string hardware_id\n",
                "diagnostic_msgs/KeyValue[] values\n"
            ),
            MessageType::DiagnosticArray => {
                "std_msgs/Header header\ndiagnostic_msgs/DiagnosticStatus[] status\n"
            }
            MessageType::Pose => {
                "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"
            }
            MessageType::PoseWithCovariance => "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
            MessageType::Twist => "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
            MessageType::TwistWithCovariance => {
                "geometry_msgs/Twist twist\nfloat64[36] covariance\n"
            }
            MessageType::Odometry => concat!(
                "std_msgs/Header header\n",
                "string child_frame_id\n",
                "geometry_msgs/PoseWithCovariance pose\n",
                "geometry_msgs/TwistWithCovariance twist\n"
            ),
        }
    }

    /// The nested types used directly by the fields, in field order.
    fn fields(self) -> &'static [MessageType] {
        use MessageType as M;
        match self {
            M::Time
            | M::String
            | M::MultiArrayDimension
            | M::Vector3
            | M::Quaternion
            | M::Point
            | M::KeyValue => &[],
            M::Header => &[M::Time],
            M::MultiArrayLayout => &[M::MultiArrayDimension],
            M::UInt16MultiArray => &[M::MultiArrayLayout],
            M::Wrench => &[M::Vector3],
            M::WrenchStamped => &[M::Header, M::Wrench],
            M::Transform => &[M::Vector3, M::Quaternion],
            M::TransformStamped => &[M::Header, M::Transform],
            M::JointState => &[M::Header],
            M::Imu => &[M::Header, M::Quaternion, M::Vector3],
            M::TfMessage => &[M::TransformStamped],
            M::Clock => &[M::Time],
            M::PointStamped => &[M::Header, M::Point],
            M::DiagnosticStatus => &[M::KeyValue],
            M::DiagnosticArray => &[M::Header, M::DiagnosticStatus],
            M::Pose => &[M::Point, M::Quaternion],
            M::PoseWithCovariance => &[M::Pose],
            M::Twist => &[M::Vector3],
            M::TwistWithCovariance => &[M::Twist],
            M::Odometry => &[M::Header, M::PoseWithCovariance, M::TwistWithCovariance],
        }
    }
}

fn collect(ty: MessageType, out: &mut Vec<MessageType>) {
    for &f in ty.fields() {
        if !out.contains(&f) {
            out.push(f);
            collect(f, out);
        }
    }
}

/// The full `ros2msg` schema text of `ty` as rosbag2 stores it: the type's definition, then for each nested type
/// (depth first, once each) a line of 80 `=`, `MSG: pkg/Type` and its definition.
pub fn definition(ty: MessageType) -> String {
    let mut deps = Vec::new();
    collect(ty, &mut deps);
    let mut s = ty.own_definition().to_string();
    for d in deps {
        s.push_str(&"=".repeat(80));
        s.push_str("\nMSG: ");
        s.push_str(&d.msg_name());
        s.push('\n');
        s.push_str(d.own_definition());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tf_message_lists_every_nested_type_once() {
        let d = definition(MessageType::TfMessage);
        assert!(d.starts_with("geometry_msgs/TransformStamped[] transforms\n"));
        for t in [
            "geometry_msgs/TransformStamped",
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/Transform",
            "geometry_msgs/Vector3",
            "geometry_msgs/Quaternion",
        ] {
            assert_eq!(
                d.matches(&format!("\nMSG: {t}\n")).count(),
                1,
                "{t} in\n{d}"
            );
        }
        assert_eq!(d.matches(&format!("{}\nMSG: ", "=".repeat(80))).count(), 6);
    }
}
