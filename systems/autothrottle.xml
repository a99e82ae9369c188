<?xml version="1.0"?>
<!--
  autothrottle: calibrated-airspeed hold for the two engines of the ce500tvc.

  INTERFACE
    in : ap/autoland-engage, ap/speed-cmd-kts (KCAS target), velocities/vc-kts,
         fcs/throttle-cmd-norm[i] (pilot / trim throttle), ap/flare-active, ap/touchdown
         (systems/autoland.xml).
    out: fcs/throttle-pos-norm[0], fcs/throttle-pos-norm[1] (JSBSim's own properties).
  LAW (engaged)
    e_v = V_cmd - V_c (kt)
    throttle = clip(throttle_cmd[0] + K_p e_v + K_i int(e_v), 0, 1)
    K_p = 0.05 /kt, K_i = 0.01 /(kt s). The trim throttle (fcs/throttle-cmd-norm, set by the
    JSBSim trim) is the feed-forward, so an engagement after a trim is bumpless.
    Anti-windup: the integrator holds while the sum is beyond [0, 1] in the direction of
    e_v, and resets to zero while disengaged.
    Retard: after touchdown the target is idle (0); in the flare only below
    ap/autothrottle/retard-height-ft of gear height, 0 by default, so the speed hold flies the
    flare and thrust is cut at touchdown. The thrust-vectoring nozzle is a pitch effector only
    while there is thrust: with the retard at 30 ft (until 2026-12-16) the thrust fell to idle
    (about 1000 to 130 lbf) at flare entry and the nozzle's share of the pitch authority went
    with it, exactly when the flare needs it. Measured (docs/controllers.md, "Sixth session"):
    the fuzzy map alone (augmentation none) in calm air sinks 2.06-2.12 ft/s at touchdown with
    the speed hold in the flare against 5.22 with the 30 ft retard; in ten-run Monte Carlo
    campaigns (wind up to 15 kt, Milspec severity 3) the fuzzy controller's touchdown sinks mean 3.32
    (seeds 31-35) and 3.54 (21-25) against 3.66 (31-34) and 3.68 (21-25) ft/s. A larger value
    restores a retard in the flare (at or below that gear height).
  The throttle then passes a 0.5 /s rate limiter (the engine adds its own spool lag).
  Disengaged: each throttle follows its own fcs/throttle-cmd-norm[i] (through the limiter).
  External (ap/throttle-mode = 1): a controller that commands the engines itself (the
    sliding-mode controller's thrust F, paper Eq. 16) sets fcs/ext/throttle-cmd-norm; both
    throttles follow it through the same rate limiter, and the speed hold above is off (its
    integrator reset). The mode switch wins over the retard: the controller decides the thrust
    until it hands back (mode 0, e.g. on the runway).
-->
<system name="autothrottle">
  <property value="115.0"> ap/speed-cmd-kts </property>
  <property value="0.05"> ap/autothrottle/kp-per-kt </property>
  <property value="0.01"> ap/autothrottle/ki-per-kt-s </property>
  <property value="0.0"> ap/autothrottle/retard-height-ft </property>
  <property value="0"> ap/throttle-mode </property>
  <property value="0"> fcs/ext/throttle-cmd-norm </property>

  <channel name="autothrottle">
    <fcs_function name="ap/autothrottle/speed-error-kts">
      <function> <difference> <property> ap/speed-cmd-kts </property>
                              <property> velocities/vc-kts </property> </difference> </function>
    </fcs_function>
    <switch name="ap/autothrottle/retard">
      <default value="0"/>
      <test logic="AND" value="1">
        ap/autoland-engage == 1
        <test logic="OR">
          ap/touchdown == 1
          <test logic="AND">
            ap/flare-active == 1
            ap/runway/gear-height-ft le ap/autothrottle/retard-height-ft
          </test>
        </test>
      </test>
    </switch>
    <!-- integrator trigger: -1 resets, 1 holds, 0 integrates. It holds while
         simulation/dt is 0 (JSBSim's IC and trim iterations), because the pid component
         integrates with the nominal frame time even then. -->
    <switch name="ap/autothrottle/int-trigger">
      <default value="0"/>
      <test value="-1"> ap/autoland-engage == 0 </test>
      <test value="-1"> ap/throttle-mode == 1 </test>
      <test value="1"> ap/autothrottle/retard == 1 </test>
      <test value="1"> simulation/dt lt 0.000001 </test>
      <test logic="AND" value="1">
        ap/autothrottle/sum-norm ge 1.0
        ap/autothrottle/speed-error-kts gt 0
      </test>
      <test logic="AND" value="1">
        ap/autothrottle/sum-norm le 0.0
        ap/autothrottle/speed-error-kts lt 0
      </test>
    </switch>
    <pid name="ap/autothrottle/integral-norm">
      <input> ap/autothrottle/speed-error-kts </input>
      <kp> 0.0 </kp>
      <ki> ap/autothrottle/ki-per-kt-s </ki>
      <kd> 0.0 </kd>
      <trigger> ap/autothrottle/int-trigger </trigger>
    </pid>
    <fcs_function name="ap/autothrottle/sum-norm">
      <function> <sum>
        <property> fcs/throttle-cmd-norm[0] </property>
        <product> <property> ap/autothrottle/kp-per-kt </property>
                  <property> ap/autothrottle/speed-error-kts </property> </product>
        <property> ap/autothrottle/integral-norm </property>
      </sum> </function>
    </fcs_function>
    <pure_gain name="ap/autothrottle/hold-norm">
      <input> ap/autothrottle/sum-norm </input>
      <gain> 1.0 </gain>
      <clipto> <min> 0.0 </min> <max> 1.0 </max> </clipto>
    </pure_gain>
    <switch name="ap/autothrottle/target-0-norm">
      <default value="fcs/throttle-cmd-norm[0]"/>
      <test value="fcs/ext/throttle-cmd-norm"> ap/throttle-mode == 1 </test>
      <test value="0"> ap/autothrottle/retard == 1 </test>
      <test value="ap/autothrottle/hold-norm"> ap/autoland-engage == 1 </test>
    </switch>
    <switch name="ap/autothrottle/target-1-norm">
      <default value="fcs/throttle-cmd-norm[1]"/>
      <test value="fcs/ext/throttle-cmd-norm"> ap/throttle-mode == 1 </test>
      <test value="0"> ap/autothrottle/retard == 1 </test>
      <test value="ap/autothrottle/hold-norm"> ap/autoland-engage == 1 </test>
    </switch>
    <actuator name="ap/autothrottle/throttle-0">
      <input> ap/autothrottle/target-0-norm </input>
      <rate_limit> 0.5 </rate_limit>
      <clipto> <min> 0.0 </min> <max> 1.0 </max> </clipto>
      <output> fcs/throttle-pos-norm[0] </output>
    </actuator>
    <actuator name="ap/autothrottle/throttle-1">
      <input> ap/autothrottle/target-1-norm </input>
      <rate_limit> 0.5 </rate_limit>
      <clipto> <min> 0.0 </min> <max> 1.0 </max> </clipto>
      <output> fcs/throttle-pos-norm[1] </output>
    </actuator>
  </channel>
</system>
