<?xml version="1.0"?>
<!--
  actuators: elevator, thrust-vector (TVC), aileron and rudder actuators of the ce500tvc.

  Each channel: command (deg) -> position clip -> actuator (first-order lag, then rate
  limit; JSBSim <actuator>) -> position (deg) -> radians for the aerodynamics / thrusters.
  The command is clipped BEFORE the actuator so the rate limiter never winds up beyond the
  position limit (JSBSim clips an actuator's output after its rate limiter).

  Limits and dynamics (JSBSim <lag> is the corner frequency C1 in C1/(s + C1), rad/s):
    elevator  +-20 deg (paper Table 2, delta_E), 40 deg/s, C1 = 20 rad/s (tau 0.05 s)
    TVC       +-20 deg (paper Table 2, delta_T), 30 deg/s, C1 = 10 rad/s (tau 0.10 s)
    aileron   +-20 deg, 40 deg/s, C1 = 20 rad/s
    rudder    +-25 deg, 40 deg/s, C1 = 20 rad/s
  The rates and lags are assumptions [A]: 40 deg/s and 0.05 s are the order of an
  electro-hydraulic autopilot surface servo; the nozzle is taken slower (heavier moving
  part, a retrofit) but still well above the bandwidth the paper's controllers use (its
  Fig. 6 TVC histories vary over seconds). The paper gives no rates.

  Pitch-mode switch (ap/pitch-mode):
    0  baseline: elevator = 20 deg * (fcs/elevator-cmd-norm + fcs/pitch-trim-cmd-norm)
       (pilot and trim; JSBSim's trim moves pitch-trim-cmd-norm) + ap/elevator-cmd-deg
       (systems/autoland.xml); TVC = 0 deg (the baseline does not use the nozzle).
    1  external: elevator = fcs/ext/elevator-cmd-deg, TVC = fcs/ext/tvc-cmd-deg (total
       commands, trim included).
  Aileron = -20 deg * (fcs/aileron-cmd-norm + fcs/roll-trim-cmd-norm) + ap/aileron-cmd-deg;
  rudder = -25 deg * (fcs/rudder-cmd-norm + fcs/yaw-trim-cmd-norm) + ap/rudder-cmd-deg (the minus signs keep JSBSim's stick/pedal sense:
  positive aileron-cmd-norm rolls right, positive rudder-cmd-norm yaws right, whereas
  the Delft surface angles are positive for left roll / left yaw; see aircraft file).

  TVC to thrusters: propulsion/engine[i]/pitch-angle-rad = +dT (rad), i = 0, 1. A positive
  JSBSim thruster pitch angle tilts the thrust axis up; at the nozzle, aft of the CG, this
  gives a nose-down moment (tests/sim/test_aircraft.py checks sign and size).

  The lag and rate limit of the elevator and TVC actuators are properties (defaults below, the
  values above), so a Monte Carlo run can degrade them (coordland.montecarlo):
  fcs/elevator/lag-rad_sec, fcs/elevator/rate-limit-dps, fcs/tvc/lag-rad_sec,
  fcs/tvc/rate-limit-dps. The allocator keeps the nominal rates (read from here): a degraded
  actuator is not known to the controller.

  Outputs: fcs/elevator-pos-deg, fcs/elevator-pos-rad, fcs/tvc-pos-deg, fcs/tvc-pos-rad,
  fcs/aileron-pos-deg, fcs/aileron-pos-rad, fcs/rudder-pos-deg, fcs/rudder-pos-rad.
  Inputs from other systems: ap/elevator-cmd-deg, ap/aileron-cmd-deg, ap/rudder-cmd-deg.
-->
<system name="actuators">
  <property value="0"> ap/pitch-mode </property>
  <property value="0"> fcs/ext/elevator-cmd-deg </property>
  <property value="0"> fcs/ext/tvc-cmd-deg </property>
  <property value="20.0"> fcs/elevator/lag-rad_sec </property>
  <property value="40.0"> fcs/elevator/rate-limit-dps </property>
  <property value="10.0"> fcs/tvc/lag-rad_sec </property>
  <property value="30.0"> fcs/tvc/rate-limit-dps </property>

  <channel name="elevator">
    <fcs_function name="fcs/elevator/baseline-cmd-deg">
      <function> <sum>
        <product> <sum> <property> fcs/elevator-cmd-norm </property> <property> fcs/pitch-trim-cmd-norm </property> </sum>
                  <value> 20.0 </value> </product>
        <property> ap/elevator-cmd-deg </property>
      </sum> </function>
    </fcs_function>
    <switch name="fcs/elevator/cmd-raw-deg">
      <default value="fcs/elevator/baseline-cmd-deg"/>
      <test value="fcs/ext/elevator-cmd-deg"> ap/pitch-mode == 1 </test>
    </switch>
    <pure_gain name="fcs/elevator/cmd-deg">
      <input> fcs/elevator/cmd-raw-deg </input>
      <gain> 1.0 </gain>
      <clipto> <min> -20.0 </min> <max> 20.0 </max> </clipto>
    </pure_gain>
    <actuator name="fcs/elevator/actuator">
      <input> fcs/elevator/cmd-deg </input>
      <lag> fcs/elevator/lag-rad_sec </lag>
      <rate_limit> fcs/elevator/rate-limit-dps </rate_limit>
      <clipto> <min> -20.0 </min> <max> 20.0 </max> </clipto>
      <output> fcs/elevator-pos-deg </output>
    </actuator>
    <pure_gain name="fcs/elevator/pos-rad">
      <input> fcs/elevator-pos-deg </input>
      <gain> 0.017453292519943295 </gain>
      <output> fcs/elevator-pos-rad </output>
    </pure_gain>
  </channel>

  <channel name="thrust vector">
    <switch name="fcs/tvc/cmd-raw-deg">
      <default value="0.0"/>
      <test value="fcs/ext/tvc-cmd-deg"> ap/pitch-mode == 1 </test>
    </switch>
    <pure_gain name="fcs/tvc/cmd-deg">
      <input> fcs/tvc/cmd-raw-deg </input>
      <gain> 1.0 </gain>
      <clipto> <min> -20.0 </min> <max> 20.0 </max> </clipto>
    </pure_gain>
    <actuator name="fcs/tvc/actuator">
      <input> fcs/tvc/cmd-deg </input>
      <lag> fcs/tvc/lag-rad_sec </lag>
      <rate_limit> fcs/tvc/rate-limit-dps </rate_limit>
      <clipto> <min> -20.0 </min> <max> 20.0 </max> </clipto>
      <output> fcs/tvc-pos-deg </output>
    </actuator>
    <pure_gain name="fcs/tvc-pos-rad">
      <input> fcs/tvc-pos-deg </input>
      <gain> 0.017453292519943295 </gain>
      <output> propulsion/engine[0]/pitch-angle-rad </output>
      <output> propulsion/engine[1]/pitch-angle-rad </output>
    </pure_gain>
  </channel>

  <channel name="aileron">
    <fcs_function name="fcs/aileron/cmd-deg">
      <function> <sum>
        <product> <sum> <property> fcs/aileron-cmd-norm </property> <property> fcs/roll-trim-cmd-norm </property> </sum>
                  <value> -20.0 </value> </product>
        <property> ap/aileron-cmd-deg </property>
      </sum> </function>
      <clipto> <min> -20.0 </min> <max> 20.0 </max> </clipto>
    </fcs_function>
    <actuator name="fcs/aileron/actuator">
      <input> fcs/aileron/cmd-deg </input>
      <lag> 20.0 </lag>
      <rate_limit> 40.0 </rate_limit>
      <clipto> <min> -20.0 </min> <max> 20.0 </max> </clipto>
      <output> fcs/aileron-pos-deg </output>
    </actuator>
    <pure_gain name="fcs/aileron-pos-rad">
      <input> fcs/aileron-pos-deg </input>
      <gain> 0.017453292519943295 </gain>
    </pure_gain>
  </channel>

  <channel name="rudder">
    <fcs_function name="fcs/rudder/cmd-deg">
      <function> <sum>
        <product> <sum> <property> fcs/rudder-cmd-norm </property> <property> fcs/yaw-trim-cmd-norm </property> </sum>
                  <value> -25.0 </value> </product>
        <property> ap/rudder-cmd-deg </property>
      </sum> </function>
      <clipto> <min> -25.0 </min> <max> 25.0 </max> </clipto>
    </fcs_function>
    <actuator name="fcs/rudder/actuator">
      <input> fcs/rudder/cmd-deg </input>
      <lag> 20.0 </lag>
      <rate_limit> 40.0 </rate_limit>
      <clipto> <min> -25.0 </min> <max> 25.0 </max> </clipto>
      <output> fcs/rudder-pos-deg </output>
    </actuator>
    <pure_gain name="fcs/rudder/pos-rad">
      <input> fcs/rudder-pos-deg </input>
      <gain> 0.017453292519943295 </gain>
      <output> fcs/rudder-pos-rad </output>
    </pure_gain>
  </channel>
</system>
