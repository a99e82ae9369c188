<?xml version="1.0"?>
<!--
  autoland: the baseline vertical autoland of the ce500tvc: glide-slope hold, exponential
  flare, touchdown (de-rotation and brakes), and the pitch inner loop that drives
  ap/elevator-cmd-deg (added to the trim elevator in systems/actuators.xml).

  INTERFACE (coordland/props.py)
    in : ap/autoland-engage (1 engages), ap/hdot-source (0 internal glide slope,
         1 ap/ext/hdot-cmd-fps with the flare below internal, 2 ap/ext/hdot-cmd-fps in the
         flare too: coordland's coordinated flare, coordland/flare.py), ap/ext/hdot-cmd-fps,
         ap/runway/along-track-m, ap/runway/gear-height-ft, ap/runway/along-speed-fps
         (systems/runway_geometry.xml).
    out: ap/hdot-cmd-fps, ap/glideslope-h-ft, ap/flare-active, ap/touchdown,
         ap/nose-down, ap/elevator-cmd-deg, fcs/left-brake-cmd-norm, fcs/right-brake-cmd-norm.

  GLIDE SLOPE (all heights are of the main-wheel contact points above the threshold)
    h_gs(x)  = TCH - x tan(gamma_gs)              x = along-track distance, ft
    hdot_gs  = -V_x tan(gamma_gs)                 V_x = ground speed along the lane
    hdot_cmd = clamp(hdot_gs + K_h (h_gs - h), hdot_min, 0)
    Below the slope K_h (h_gs - h) > -hdot_gs saturates the command at 0: the vehicle
    holds its altitude until the slope comes down to it (capture from below). Above it
    the command goes down to hdot_min (capture from above). TCH = 50 ft, gamma_gs = 3 deg,
    K_h = 0.15 1/s, hdot_min = -18 fps (1080 fpm; the idle descent at 115 KCAS is about
    -25 fps).
  FLARE (exponential, with a touchdown-sink bias)
    Engages, and latches, when h <= h_f = 30 ft (ap/flare/height-ft).  hdot_cmd = -h / tau +
    hdot_td, hdot_td = -1.5 fps (ap/flare/hdot-td-fps). tau = h_f / (V_x tan(gamma_gs) +
    hdot_td) makes hdot_cmd continuous with the glide slope at entry (tau is latched at entry;
    about 3.5 s at 115 KCAS). ap/flare-active also tells coordland when a vehicle flares; with
    ap/hdot-source = 2 the command in the flare is coordland's (the same profile family, run
    to the team's touchdown time).
    Without the bias h(t) = h_f e^(-t/tau) never reaches the ground.
  PITCH INNER LOOP
    e_h       = hdot_cmd - hdot                             (fps)
    theta_cmd = alpha_f + gamma_cmd + K_p e_h + K_i int(e_h) (deg), clipped to [-6, 10]
      gamma_cmd = asin(hdot_cmd / V_t); alpha_f = alpha through a 5 s first-order lag
      (the attitude that would fly gamma_cmd at the present alpha: a feed-forward).
      The integrator is held while theta_cmd is clipped in the direction of e_h
      (anti-windup), held after main-gear touchdown and reset while disengaged.
    de_ap     = -K_theta (theta_cmd - theta) + K_q q        (deg; de > 0 is nose down)
    Gains: K_p = 0.6 deg/fps, K_i = 0.1 deg/ft, K_theta = 1.0, K_q = 0.5 deg/(deg/s) (the property values below).
  TOUCHDOWN
    ap/touchdown latches at the first main-gear contact: theta_cmd then ramps from the
    present attitude down to -1 deg at 1.5 deg/s (the nose is lowered onto its gear).
    ap/nose-down latches at nose-gear contact; the brakes then ramp to 0.4 at 0.25 /s.
    The throttles go to idle in the flare (systems/autothrottle.xml).
-->
<system name="autoland">
  <property value="0"> ap/autoland-engage </property>
  <property value="0"> ap/hdot-source </property>
  <property value="0"> ap/ext/hdot-cmd-fps </property>

  <property value="3.0"> ap/glideslope/angle-deg </property>
  <property value="50.0"> ap/glideslope/tch-ft </property>
  <property value="0.15"> ap/glideslope/k-h-per-s </property>
  <property value="-18.0"> ap/glideslope/hdot-min-fps </property>
  <property value="30.0"> ap/flare/height-ft </property>
  <property value="-1.5"> ap/flare/hdot-td-fps </property>
  <property value="1.0"> ap/flare/lead-s </property>

  <property value="0.6"> ap/pitch/kp-deg-per-fps </property>
  <property value="0.1"> ap/pitch/ki-deg-per-ft </property>
  <property value="-6.0"> ap/pitch/theta-min-deg </property>
  <property value="10.0"> ap/pitch/theta-max-deg </property>
  <property value="1.0"> ap/pitch/k-theta </property>
  <property value="0.5"> ap/pitch/k-q-s </property>

  <property value="-1.0"> ap/derotation/theta-target-deg </property>
  <property value="0.4"> ap/brake/cmd-norm </property>

  <channel name="guidance">
    <fcs_function name="ap/glideslope/tan-gamma">
      <function> <tan> <product> <property> ap/glideslope/angle-deg </property>
                                 <value> 0.017453292519943295 </value> </product> </tan> </function>
    </fcs_function>
    <fcs_function name="ap/glideslope-h-ft">
      <function> <difference> <property> ap/glideslope/tch-ft </property>
        <product> <property> ap/runway/along-track-m </property> <value> 3.280839895013123 </value>
                  <property> ap/glideslope/tan-gamma </property> </product> </difference> </function>
    </fcs_function>
    <fcs_function name="ap/glideslope/hdot-ff-fps">
      <function> <product> <value> -1.0 </value> <property> ap/runway/along-speed-fps </property>
                           <property> ap/glideslope/tan-gamma </property> </product> </function>
    </fcs_function>
    <fcs_function name="ap/glideslope/hdot-cmd-fps">
      <function> <sum> <property> ap/glideslope/hdot-ff-fps </property>
        <product> <property> ap/glideslope/k-h-per-s </property>
          <difference> <property> ap/glideslope-h-ft </property>
                       <property> ap/runway/gear-height-ft </property> </difference> </product>
      </sum> </function>
      <clipto> <min> ap/glideslope/hdot-min-fps </min> <max> 0.0 </max> </clipto>
    </fcs_function>

    <switch name="ap/flare-active">
      <default value="0"/>
      <test logic="AND" value="1">
        ap/autoland-engage == 1
        <test logic="OR">
          ap/flare-active == 1
          ap/runway/gear-height-ft le ap/flare/height-ft
        </test>
      </test>
    </switch>
    <fcs_function name="ap/flare/tau-live-s">
      <function> <quotient> <property> ap/flare/height-ft </property>
        <max> <value> 1.0 </value>
          <sum> <product> <property> ap/runway/along-speed-fps </property>
                          <property> ap/glideslope/tan-gamma </property> </product>
                <property> ap/flare/hdot-td-fps </property> </sum> </max>
      </quotient> </function>
    </fcs_function>
    <switch name="ap/flare/tau-s">
      <default value="ap/flare/tau-live-s"/>
      <test logic="AND" value="ap/flare/tau-s">
        ap/flare-active == 1
        ap/flare/tau-s gt 0
      </test>
    </switch>
    <fcs_function name="ap/flare/hdot-cmd-fps">
      <function> <sum>
        <quotient> <product> <value> -1.0 </value>
                             <max> <value> 0.0 </value> <property> ap/runway/gear-height-ft </property> </max> </product>
                   <property> ap/flare/tau-s </property> </quotient>
        <property> ap/flare/hdot-td-fps </property>
      </sum> </function>
    </fcs_function>

    <switch name="ap/touchdown">
      <default value="0"/>
      <test logic="AND" value="1">
        ap/autoland-engage == 1
        <test logic="OR">
          ap/touchdown == 1
          gear/unit[1]/WOW == 1
          gear/unit[2]/WOW == 1
        </test>
      </test>
    </switch>
    <switch name="ap/nose-down">
      <default value="0"/>
      <test logic="AND" value="1">
        ap/touchdown == 1
        <test logic="OR">
          ap/nose-down == 1
          gear/unit[0]/WOW == 1
        </test>
      </test>
    </switch>

    <switch name="ap/hdot-cmd-fps">
      <default value="ap/glideslope/hdot-cmd-fps"/>
      <test value="ap/ext/hdot-cmd-fps"> ap/hdot-source == 2 </test>
      <test value="ap/flare/hdot-cmd-fps"> ap/flare-active == 1 </test>
      <test value="ap/ext/hdot-cmd-fps"> ap/hdot-source == 1 </test>
    </switch>
  </channel>

  <channel name="pitch inner loop">
    <fcs_function name="ap/pitch/hdot-error-fps">
      <function> <difference> <property> ap/hdot-cmd-fps </property>
                              <property> velocities/h-dot-fps </property> </difference> </function>
    </fcs_function>
    <fcs_function name="ap/pitch/gamma-cmd-deg">
      <function> <product> <value> 57.29577951308232 </value>
        <asin> <min> <value> 0.5 </value> <max> <value> -0.5 </value>
          <quotient> <property> ap/hdot-cmd-fps </property>
                     <max> <value> 50.0 </value> <property> velocities/vt-fps </property> </max> </quotient>
        </max> </min> </asin> </product> </function>
    </fcs_function>
    <!-- alpha through a 5 s lag. An <actuator> is used as the lag because JSBSim
         re-initialises actuators during trim, so alpha_f equals the trimmed alpha. -->
    <actuator name="ap/pitch/alpha-filtered-deg">
      <input> aero/alpha-deg </input>
      <lag> 1.0 </lag>
    </actuator>
    <!-- integrator trigger: -1 resets, 1 holds, 0 integrates. It holds while
         simulation/dt is 0 (JSBSim's IC and trim iterations), because the pid component
         integrates with the nominal frame time even then. -->
    <switch name="ap/pitch/int-trigger">
      <default value="0"/>
      <test value="-1"> ap/autoland-engage == 0 </test>
      <test value="1"> ap/touchdown == 1 </test>
      <test value="1"> simulation/dt lt 0.000001 </test>
      <test logic="AND" value="1">
        ap/pitch/theta-cmd-raw-deg ge ap/pitch/theta-max-deg
        ap/pitch/hdot-error-fps gt 0
      </test>
      <test logic="AND" value="1">
        ap/pitch/theta-cmd-raw-deg le ap/pitch/theta-min-deg
        ap/pitch/hdot-error-fps lt 0
      </test>
    </switch>
    <pid name="ap/pitch/hdot-integral-deg">
      <input> ap/pitch/hdot-error-fps </input>
      <kp> 0.0 </kp>
      <ki> ap/pitch/ki-deg-per-ft </ki>
      <kd> 0.0 </kd>
      <trigger> ap/pitch/int-trigger </trigger>
    </pid>
    <!-- flare lead: the flare command's own rate hddot_cmd = -hdot/tau asks for a path
         rate gamma_dot = hddot_cmd / V, which needs alpha about gamma_dot / Z_alpha ahead of
         the path (Z_alpha = qbar S CL_alpha /(m V), about 1 1/s at 110 kt): lead 1.0 s. -->
    <fcs_function name="ap/flare/theta-lead-deg">
      <function> <product>
        <property> ap/flare-active </property>
        <property> ap/flare/lead-s </property>
        <value> -57.29577951308232 </value>
        <quotient> <property> velocities/h-dot-fps </property>
          <product> <property> ap/flare/tau-s </property>
                    <max> <value> 50.0 </value> <property> velocities/vt-fps </property> </max> </product>
        </quotient>
      </product> </function>
    </fcs_function>
    <fcs_function name="ap/pitch/theta-cmd-raw-deg">
      <function> <sum>
        <property> ap/pitch/alpha-filtered-deg </property>
        <property> ap/pitch/gamma-cmd-deg </property>
        <property> ap/flare/theta-lead-deg </property>
        <product> <property> ap/pitch/kp-deg-per-fps </property> <property> ap/pitch/hdot-error-fps </property> </product>
        <property> ap/pitch/hdot-integral-deg </property>
      </sum> </function>
    </fcs_function>
    <pure_gain name="ap/pitch/theta-cmd-air-deg">
      <input> ap/pitch/theta-cmd-raw-deg </input>
      <gain> 1.0 </gain>
      <clipto> <min> ap/pitch/theta-min-deg </min> <max> ap/pitch/theta-max-deg </max> </clipto>
    </pure_gain>
    <!-- de-rotation: follows theta in the air, then ramps down at 1.5 deg/s -->
    <switch name="ap/derotation/target-deg">
      <default value="attitude/theta-deg"/>
      <test value="ap/derotation/theta-target-deg"> ap/touchdown == 1 </test>
    </switch>
    <actuator name="ap/derotation/theta-cmd-deg">
      <input> ap/derotation/target-deg </input>
      <rate_limit sense="incr"> 100.0 </rate_limit>
      <rate_limit sense="decr"> 1.5 </rate_limit>
    </actuator>
    <switch name="ap/pitch/theta-cmd-deg">
      <default value="ap/pitch/theta-cmd-air-deg"/>
      <test value="ap/derotation/theta-cmd-deg"> ap/touchdown == 1 </test>
    </switch>
    <fcs_function name="ap/pitch/theta-error-deg">
      <function> <difference> <property> ap/pitch/theta-cmd-deg </property>
                              <property> attitude/theta-deg </property> </difference> </function>
    </fcs_function>
    <fcs_function name="ap/pitch/elevator-law-deg">
      <function> <sum>
        <product> <value> -1.0 </value> <property> ap/pitch/k-theta </property>
                  <property> ap/pitch/theta-error-deg </property> </product>
        <product> <property> ap/pitch/k-q-s </property> <property> velocities/q-rad_sec </property>
                  <value> 57.29577951308232 </value> </product>
      </sum> </function>
    </fcs_function>
    <switch name="ap/elevator-cmd-deg">
      <default value="0"/>
      <test value="ap/pitch/elevator-law-deg"> ap/autoland-engage == 1 </test>
    </switch>
  </channel>

  <channel name="brakes">
    <switch name="ap/brake/target-norm">
      <default value="0"/>
      <test value="ap/brake/cmd-norm"> ap/nose-down == 1 </test>
    </switch>
    <actuator name="ap/brake/actuator">
      <input> ap/brake/target-norm </input>
      <rate_limit> 0.25 </rate_limit>
      <clipto> <min> 0.0 </min> <max> 1.0 </max> </clipto>
      <output> fcs/left-brake-cmd-norm </output>
      <output> fcs/right-brake-cmd-norm </output>
    </actuator>
  </channel>
</system>
