# The topic contract of the aerostat_allocator node (aerostat_ros.nodes.allocator_node).
# A topic written `ref: NODE/KEY` is the same topic as in that node's contract (name, type, joints, fields),
# seen from this node (its own direction); so the sim and the allocator cannot disagree about it.
node: aerostat_allocator
frames:
  body: base_link        # FLU; wrench requests must carry this frame_id

topics:
  wrench_request:
    name: wrench_request
    type: geometry_msgs/msg/WrenchStamped
    direction: subscribe
    frame: base_link
    qos: {reliability: reliable, depth: 10}
    fields:
      wrench.force: {unit: N, meaning: requested thrust force on the hull, base_link (FLU)}
      wrench.torque: {unit: N m, meaning: requested moment about the hull centre, base_link (FLU)}
  thruster_command:
    ref: aerostat_sim/thruster_command
    direction: publish
  power_flow:
    ref: aerostat_sim/power_flow
    direction: subscribe
  achieved:
    name: allocation/achieved
    type: geometry_msgs/msg/WrenchStamped
    direction: publish
    frame: base_link
    qos: {reliability: reliable, depth: 10}
    fields:
      wrench.force: {unit: N, meaning: "force of the commanded thrusts, h(delta) f, FLU (equal to the request when it is feasible)"}
      wrench.torque: {unit: N m, meaning: its moment about the hull centre, FLU}
  diagnostics:
    name: /diagnostics
    type: diagnostic_msgs/msg/DiagnosticArray
    direction: publish
    rate: 1.0
    qos: {reliability: reliable, depth: 10}
    fields:
      status: {meaning: "one status 'aerostat_allocator': residual force and moment, saturated and rate-limited thrusters, failed thrusters, requests accepted and rejected, the power budget's thrust cap (from power/flow) and whether it binds"}
