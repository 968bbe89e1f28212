<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="DOBController"
  guid="{9d3e7a41-ce15-4c2b-8f60-d0bc0c150004}"
  description="Disturbance-observer based controller of the CE 150 (PD + feed-forward outer loop, DOB inner loop per axis), with PD and PID baselines; after Salihbegović, Šokić, Osmić, Hebibović, &quot;High Performance Disturbance Observer based Control of the Nonlinear 2DOF Helicopter System&quot;, University of Sarajevo (eqs. 1-34, Table II)"
  author="ce150-fmi contributors"
  version="0.1.0"
  copyright="Copyright (c) the ce150-fmi contributors"
  license="MIT OR Apache-2.0"
  generationTool="ce150-fmi 0.1.0"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="DOBController"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="1/s2"><BaseUnit s="-2"/></Unit>
    <Unit name="MU"/>
    <Unit name="MU/s"><BaseUnit s="-1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m/MU"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m/MU2"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="N.m/(rad.s)"><BaseUnit kg="1" m="2" s="-3" rad="-1"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="ControlMode" description="The control law">
      <Enumeration>
        <Item name="dob" value="1" description="The paper's disturbance-observer based control"/>
        <Item name="pd" value="2" description="PD baseline (observer off)"/>
        <Item name="pid" value="3" description="PID baseline"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Events"/>
    <Category name="logCalls" description="Every FMI call"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors"/>
    <Category name="logStatusFatal" description="Fatal errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="60" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="psi_ref" valueReference="0" description="Elevation reference" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0" min="-0.7853981633974483" max="0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="phi_ref" valueReference="1" description="Azimuth reference" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0" min="-2.2689280275926285" max="2.2689280275926285"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="2" description="Measured elevation" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="phi" valueReference="3" description="Measured azimuth" causality="input" variability="continuous">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="u1" valueReference="4" description="Main motor command (after saturation)" causality="output" variability="discrete" initial="calculated">
      <Real unit="MU" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="u2" valueReference="5" description="Side motor command (after saturation)" causality="output" variability="discrete" initial="calculated">
      <Real unit="MU" min="-1" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="tau_psi" valueReference="6" description="Applied elevation torque prop(u1)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau_phi" valueReference="7" description="Applied azimuth torque prop(u2)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau_dis_hat_psi" valueReference="8" description="Elevation disturbance estimate (feed-forward + observer)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau_dis_hat_phi" valueReference="9" description="Azimuth disturbance estimate (feed-forward + observer)" causality="output" variability="discrete" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="e_psi" valueReference="10" description="Elevation tracking error psi - y_ref_psi" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="e_phi" valueReference="11" description="Azimuth tracking error phi - y_ref_phi" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="y_ref_psi" valueReference="12" description="Shaped elevation reference (prefilter output)" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="y_ref_phi" valueReference="13" description="Shaped azimuth reference (prefilter output)" causality="output" variability="discrete" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="Ts" valueReference="100" description="Sample period, at most 1 ms (the rates' ranges are derived for it); a communication step must be a multiple of it" causality="parameter" variability="fixed">
      <Real unit="s" start="0.001" max="0.001"/>
    </ScalarVariable>
    <ScalarVariable name="u1_min" valueReference="101" description="Main motor lower limit" causality="parameter" variability="tunable">
      <Real unit="MU" start="0.0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="u1_max" valueReference="102" description="Main motor upper limit" causality="parameter" variability="tunable">
      <Real unit="MU" start="1.0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="u2_min" valueReference="103" description="Side motor lower limit" causality="parameter" variability="tunable">
      <Real unit="MU" start="-1.0" min="-1" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="u2_max" valueReference="104" description="Side motor upper limit" causality="parameter" variability="tunable">
      <Real unit="MU" start="1.0" min="-1" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="a1" valueReference="105" description="Main propeller coefficient of u^2 (torque to voltage map)" causality="parameter" variability="fixed">
      <Real unit="N.m/MU2" start="0.047" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="b1" valueReference="106" description="Main propeller coefficient of u" causality="parameter" variability="fixed">
      <Real unit="N.m/MU" start="0.089" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="a2" valueReference="107" description="Side propeller coefficient of u|u|" causality="parameter" variability="fixed">
      <Real unit="N.m/MU2" start="0.268" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="b2" valueReference="108" description="Side propeller coefficient of u" causality="parameter" variability="fixed">
      <Real unit="N.m/MU" start="0.0408" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="tau_g_ff" valueReference="109" description="Gravity feed-forward tau_g cos(psi) on the elevation (0 = off)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.071"/>
    </ScalarVariable>
    <ScalarVariable name="K_r_ff" valueReference="110" description="Reaction feed-forward gain K on the azimuth (0 = off)" causality="parameter" variability="fixed">
      <Real unit="N.m/MU" start="0.0352"/>
    </ScalarVariable>
    <ScalarVariable name="Tz_ff" valueReference="111" description="Reaction model zero T_z" causality="parameter" variability="fixed">
      <Real unit="s" start="2.7" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Tp_ff" valueReference="112" description="Reaction model pole T_p" causality="parameter" variability="fixed">
      <Real unit="s" start="0.75" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Tc_ff" valueReference="113" description="Target lag of the reaction feed-forward's motor-lag compensator (0 = none)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="k_psi" valueReference="114" description="Outer loop: convergence rate k (eq. 24), error pole -k: positive for stable error dynamics, from a 10 s time constant to 0.1/Ts (elevation)" causality="parameter" variability="tunable">
      <Real unit="1/s" start="2.0" min="0.1" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="k1_psi" valueReference="115" description="Outer loop: sliding-surface slope k1 (eq. 15), error pole -k1: positive for stable error dynamics, from a 10 s time constant to 0.1/Ts (elevation)" causality="parameter" variability="tunable">
      <Real unit="1/s" start="3.0" min="0.1" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="l1_psi" valueReference="116" description="Observer coefficient l1 (eqs. 29-34): product of the pole magnitudes, poles in [0.1, 0.1/Ts] 1/s (elevation)" causality="parameter" variability="tunable">
      <Real unit="1/s2" start="100.0" min="0.01" max="10000"/>
    </ScalarVariable>
    <ScalarVariable name="l2_psi" valueReference="117" description="Observer coefficient l2: sum of the pole magnitudes, poles in [0.1, 0.1/Ts] 1/s (elevation)" causality="parameter" variability="tunable">
      <Real unit="1/s" start="20.0" min="0.2" max="200"/>
    </ScalarVariable>
    <ScalarVariable name="aN_psi" valueReference="118" description="Nominal inertia a_N (elevation)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.005435"/>
    </ScalarVariable>
    <ScalarVariable name="wref_psi" valueReference="119" description="Reference prefilter bandwidth w of w^3/(s+w)^3, at most 0.1/Ts (0 = raw steps) (elevation)" causality="parameter" variability="tunable">
      <Real unit="rad/s" start="3.0" min="0" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="Tv_psi" valueReference="120" description="Velocity filter time constant (0 = plain difference) (elevation)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.02" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Tm_psi" valueReference="121" description="Motor time constant of the observer's motor model (0 = observer fed prop(u_sat)) (elevation)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.1" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Kp_psi" valueReference="122" description="PID proportional gain, at most 3 a p^2 for three poles at p = 0.1/Ts on the Table II inertia a, rounded up (0 = off) (elevation)" causality="parameter" variability="tunable">
      <Real unit="N.m/rad" start="0.06522" min="0" max="200"/>
    </ScalarVariable>
    <ScalarVariable name="Ki_psi" valueReference="123" description="PID integral gain, at most a p^3 for three poles at p = 0.1/Ts on the Table II inertia a, rounded up (0 = off) (elevation)" causality="parameter" variability="tunable">
      <Real unit="N.m/(rad.s)" start="0.02174" min="0" max="6000"/>
    </ScalarVariable>
    <ScalarVariable name="Kd_psi" valueReference="124" description="PID derivative gain, at most 3 a p for three poles at p = 0.1/Ts on the Table II inertia a, rounded up (0 = off) (elevation)" causality="parameter" variability="tunable">
      <Real unit="N.m.s/rad" start="0.02174" min="0" max="2"/>
    </ScalarVariable>
    <ScalarVariable name="psi_stop_min" valueReference="125" description="Lower end stop (observer hold) (elevation)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="-0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="psi_stop_max" valueReference="126" description="Upper end stop (observer hold) (elevation)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="stop_band_psi" valueReference="127" description="Observer hold band at the stops (0 = never hold) (elevation)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.008726646259971648" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Cff_psi" valueReference="128" description="Coulomb friction compensation (0 = off) (elevation)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.002" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="fc_band_psi" valueReference="129" description="Error band over which the friction compensation fades in (elevation)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.0017453292519943296" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="k_phi" valueReference="130" description="Outer loop: convergence rate k (eq. 24), error pole -k: positive for stable error dynamics, from a 10 s time constant to 0.1/Ts (azimuth)" causality="parameter" variability="tunable">
      <Real unit="1/s" start="2.5" min="0.1" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="k1_phi" valueReference="131" description="Outer loop: sliding-surface slope k1 (eq. 15), error pole -k1: positive for stable error dynamics, from a 10 s time constant to 0.1/Ts (azimuth)" causality="parameter" variability="tunable">
      <Real unit="1/s" start="3.0" min="0.1" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="l1_phi" valueReference="132" description="Observer coefficient l1 (eqs. 29-34): product of the pole magnitudes, poles in [0.1, 0.1/Ts] 1/s (azimuth)" causality="parameter" variability="tunable">
      <Real unit="1/s2" start="100.0" min="0.01" max="10000"/>
    </ScalarVariable>
    <ScalarVariable name="l2_phi" valueReference="133" description="Observer coefficient l2: sum of the pole magnitudes, poles in [0.1, 0.1/Ts] 1/s (azimuth)" causality="parameter" variability="tunable">
      <Real unit="1/s" start="20.0" min="0.2" max="200"/>
    </ScalarVariable>
    <ScalarVariable name="aN_phi" valueReference="134" description="Nominal inertia a_N (azimuth)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.002"/>
    </ScalarVariable>
    <ScalarVariable name="wref_phi" valueReference="135" description="Reference prefilter bandwidth w of w^3/(s+w)^3, at most 0.1/Ts (0 = raw steps) (azimuth)" causality="parameter" variability="tunable">
      <Real unit="rad/s" start="2.0" min="0" max="100"/>
    </ScalarVariable>
    <ScalarVariable name="Tv_phi" valueReference="136" description="Velocity filter time constant (0 = plain difference) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.01" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Tm_phi" valueReference="137" description="Motor time constant of the observer's motor model (0 = observer fed prop(u_sat)) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.25" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Kp_phi" valueReference="138" description="PID proportional gain, at most 3 a p^2 for three poles at p = 0.1/Ts on the Table II inertia a, rounded up (0 = off) (azimuth)" causality="parameter" variability="tunable">
      <Real unit="N.m/rad" start="0.012" min="0" max="60"/>
    </ScalarVariable>
    <ScalarVariable name="Ki_phi" valueReference="139" description="PID integral gain, at most a p^3 for three poles at p = 0.1/Ts on the Table II inertia a, rounded up (0 = off) (azimuth)" causality="parameter" variability="tunable">
      <Real unit="N.m/(rad.s)" start="0.006" min="0" max="2000"/>
    </ScalarVariable>
    <ScalarVariable name="Kd_phi" valueReference="140" description="PID derivative gain, at most 3 a p for three poles at p = 0.1/Ts on the Table II inertia a, rounded up (0 = off) (azimuth)" causality="parameter" variability="tunable">
      <Real unit="N.m.s/rad" start="0.008" min="0" max="0.6"/>
    </ScalarVariable>
    <ScalarVariable name="phi_stop_min" valueReference="141" description="Lower end stop (observer hold) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="-2.2689280275926285"/>
    </ScalarVariable>
    <ScalarVariable name="phi_stop_max" valueReference="142" description="Upper end stop (observer hold) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="2.2689280275926285"/>
    </ScalarVariable>
    <ScalarVariable name="stop_band_phi" valueReference="143" description="Observer hold band at the stops (0 = never hold) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.008726646259971648" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Cff_phi" valueReference="144" description="Coulomb friction compensation (0 = off) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.001" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="fc_band_phi" valueReference="145" description="Error band over which the friction compensation fades in (azimuth)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.0017453292519943296" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Trest_psi" valueReference="146" description="Rest time after which an unchanged measurement holds the observer, at most 10 s (0 = never) (elevation)" causality="parameter" variability="tunable">
      <Real unit="s" start="0.0" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="dumax_psi" valueReference="147" description="Slew-rate limit of the motor command on a stop, at most full scale per sample 1/Ts (0 = none) (elevation)" causality="parameter" variability="tunable">
      <Real unit="MU/s" start="0.25" min="0" max="1000"/>
    </ScalarVariable>
    <ScalarVariable name="Trest_phi" valueReference="148" description="Rest time after which an unchanged measurement holds the observer, at most 10 s (0 = never) (azimuth)" causality="parameter" variability="tunable">
      <Real unit="s" start="0.2" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="dumax_phi" valueReference="149" description="Slew-rate limit of the motor command on a stop, at most full scale per sample 1/Ts (0 = none) (azimuth)" causality="parameter" variability="tunable">
      <Real unit="MU/s" start="0.0" min="0" max="1000"/>
    </ScalarVariable>
    <ScalarVariable name="vobs_psi" valueReference="150" description="Share of the observer's model-based velocity in the error rate, the rest from the velocity filter (0 = filter only) (elevation)" causality="parameter" variability="fixed">
      <Real start="1.0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="Tu_psi" valueReference="151" description="Time constant of the motor command low-pass (0 = none) (elevation)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.02" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="db_psi" valueReference="152" description="Settle band: at rest within it around a settled reference the observer is held and the Coulomb push is off (0 = none) (elevation)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="vobs_phi" valueReference="153" description="Share of the observer's model-based velocity in the error rate, the rest from the velocity filter (0 = filter only) (azimuth)" causality="parameter" variability="fixed">
      <Real start="1.0" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="Tu_phi" valueReference="154" description="Time constant of the motor command low-pass (0 = none) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.02" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="db_phi" valueReference="155" description="Settle band: at rest within it around a settled reference the observer is held and the Coulomb push is off (0 = none) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Tc_psi" valueReference="156" description="Target lag of the motor-lag compensator on the command, dob and pd modes (0 = none) (elevation)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="Tc_phi" valueReference="157" description="Target lag of the motor-lag compensator on the command, dob and pd modes (0 = none) (azimuth)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.1" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="mode" valueReference="0" description="Control law: dob = 1 (the paper's), pd = 2 (observer off), pid = 3" causality="parameter" variability="fixed">
      <Enumeration declaredType="ControlMode" start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
