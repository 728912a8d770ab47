# The ROS 2 side of the herd_pen demo world (src/lan2cb/examples/herd_pen.yaml): four holonomic
# robots and ten herdable objects. Robots 0-1 report odometry, robots 2-3 and every object are
# tracked by motion capture (a VRPN bridge publishing geometry_msgs/PoseStamped).
# Check it with: lan2cb.ros2.fleet.load_fleet(path, world=load_world(world_path)).
domain: 0
robots:
  0: {namespace: robot0, kind: holonomic}                       # rt/robot0/cmd_vel, rt/robot0/odom
  1: {namespace: robot1, kind: holonomic, pose: {source: odom, topic: odometry/filtered}}
  2: {namespace: robot2, kind: holonomic, pose: {source: mocap, topic: /vrpn/robot2/pose}}
  3: {namespace: robot3, kind: holonomic, pose: {source: mocap, topic: /vrpn/robot3/pose}}
objects:
  0: {topic: /vrpn/sheep0/pose, message: pose_stamped}
  1: {topic: /vrpn/sheep1/pose, message: pose_stamped}
  2: {topic: /vrpn/sheep2/pose, message: pose_stamped}
  3: {topic: /vrpn/sheep3/pose, message: pose_stamped}
  4: {topic: /vrpn/sheep4/pose, message: pose_stamped}
  5: {topic: /vrpn/sheep5/pose, message: pose_stamped}
  6: {topic: /vrpn/sheep6/pose, message: pose_stamped}
  7: {topic: /vrpn/sheep7/pose, message: pose_stamped}
  8: {topic: /vrpn/sheep8/pose, message: pose_stamped}
  9: {topic: /vrpn/sheep9/pose, message: pose_stamped}
# The motion-capture origin sits at the arena's centre (7, 5), axes aligned:
# world = R(yaw) * fleet + (x, y).
transform: {x: 7.0, y: 5.0, yaw: 0.0}
qos:
  commands: {reliability: reliable, depth: 10}
  poses: {reliability: best_effort, depth: 5}
stale_pose_s: 0.5
start_timeout_s: 10.0
