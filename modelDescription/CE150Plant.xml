<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="CE150Plant"
  guid="{5f1c2b0e-ce15-40a1-8b2d-0c150e1a2002}"
  description="Humusoft CE 150 helicopter: elevation and azimuth with motors, reaction coupling, stiction and end stops; after Salihbegović, Šokić, Osmić, Hebibović, &quot;High Performance Disturbance Observer based Control of the Nonlinear 2DOF Helicopter System&quot;, University of Sarajevo (eqs. 1-34, Table II)"
  author="ce150-fmi contributors"
  version="0.1.0"
  copyright="Copyright (c) the ce150-fmi contributors"
  license="MIT OR Apache-2.0"
  generationTool="ce150-fmi 0.1.0"
  variableNamingConvention="structured"
  numberOfEventIndicators="4">
  <ModelExchange
    modelIdentifier="CE150Plant"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    canNotUseMemoryManagementFunctions="true"
    completedIntegratorStepNotNeeded="true"/>
  <CoSimulation
    modelIdentifier="CE150Plant"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s2"><BaseUnit s="-2" rad="1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m/MU"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m/MU2"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="MU"/>
    <Unit name="MU/s"><BaseUnit s="-1"/></Unit>
    <Unit name="MU/s2"><BaseUnit s="-2"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Mode changes: stick, slip, end stops"/>
    <Category name="logCalls" description="Every FMI call"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusError" description="Errors"/>
    <Category name="logStatusFatal" description="Fatal errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="30" tolerance="1e-06" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u1" valueReference="0" description="Main motor input (full scale 1 MU; the card can drive it to -1 MU, the model is meant for u1 &gt;= 0 with a DAC offset around 0)" causality="input" variability="continuous">
      <Real unit="MU" start="0.0" min="-1" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="u2" valueReference="1" description="Side motor input (full scale 1 MU)" causality="input" variability="continuous">
      <Real unit="MU" start="0.0" min="-1" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="d_psi" valueReference="2" description="External disturbance torque on the elevation axis" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="d_phi" valueReference="3" description="External disturbance torque on the azimuth axis" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="psi" valueReference="4" description="Elevation from the horizontal (rest on the lower stop at -45 deg)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="psi_dot" valueReference="5" description="Elevation rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s" derivative="5"/>
    </ScalarVariable>
    <ScalarVariable name="phi" valueReference="6" description="Azimuth" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <ScalarVariable name="phi_dot" valueReference="7" description="Azimuth rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" displayUnit="deg/s" derivative="7"/>
    </ScalarVariable>
    <ScalarVariable name="omega1" valueReference="8" description="Main rotor speed (unit DC gain: MU)" causality="output" variability="continuous" initial="calculated">
      <Real unit="MU"/>
    </ScalarVariable>
    <ScalarVariable name="omega1_dot" valueReference="9" description="Main rotor acceleration" causality="local" variability="continuous" initial="calculated">
      <Real unit="MU/s" derivative="9"/>
    </ScalarVariable>
    <ScalarVariable name="omega2" valueReference="10" description="Side rotor speed (unit DC gain: MU)" causality="output" variability="continuous" initial="calculated">
      <Real unit="MU"/>
    </ScalarVariable>
    <ScalarVariable name="omega2_dot" valueReference="11" description="Side rotor acceleration" causality="local" variability="continuous" initial="calculated">
      <Real unit="MU/s" derivative="11"/>
    </ScalarVariable>
    <ScalarVariable name="x_r" valueReference="12" description="State of the main-motor reaction filter K (T_z s + 1)/(T_p s + 1)" causality="local" variability="continuous" initial="calculated">
      <Real unit="MU"/>
    </ScalarVariable>
    <ScalarVariable name="tau1" valueReference="13" description="Main propeller torque a1 omega1^2 + b1 omega1" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau2" valueReference="14" description="Side propeller torque a2 omega2|omega2| + b2 omega2" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau_r" valueReference="15" description="Reaction torque of the main motor on the azimuth axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="der(psi_dot)" valueReference="16" description="Derivative of psi_dot" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="6"/>
    </ScalarVariable>
    <ScalarVariable name="der(phi_dot)" valueReference="17" description="Derivative of phi_dot" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="8"/>
    </ScalarVariable>
    <ScalarVariable name="der(omega1_dot)" valueReference="18" description="Derivative of omega1_dot" causality="local" variability="continuous" initial="calculated">
      <Real unit="MU/s2" derivative="10"/>
    </ScalarVariable>
    <ScalarVariable name="der(omega2_dot)" valueReference="19" description="Derivative of omega2_dot" causality="local" variability="continuous" initial="calculated">
      <Real unit="MU/s2" derivative="12"/>
    </ScalarVariable>
    <ScalarVariable name="der(x_r)" valueReference="20" description="Derivative of x_r" causality="local" variability="continuous" initial="calculated">
      <Real unit="MU/s" derivative="13"/>
    </ScalarVariable>
    <ScalarVariable name="a_psi" valueReference="100" description="Moment of inertia about the elevation axis" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.005435" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="B_psi" valueReference="101" description="Viscous friction, elevation" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.016" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="C_psi" valueReference="102" description="Coulomb friction (and stiction) torque, elevation" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.002" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="tau_g" valueReference="103" description="Gravity torque amplitude (tau_g cos psi)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.071" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="a1" valueReference="104" description="Main propeller coefficient of omega1^2" causality="parameter" variability="fixed">
      <Real unit="N.m/MU2" start="0.047" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="b1" valueReference="105" description="Main propeller coefficient of omega1" causality="parameter" variability="fixed">
      <Real unit="N.m/MU" start="0.089" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="a_phi" valueReference="106" description="Moment of inertia about the azimuth axis (constant)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.002" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="B_phi" valueReference="107" description="Viscous friction, azimuth" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.006" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="C_phi" valueReference="108" description="Coulomb friction (and stiction) torque, azimuth" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.001" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="a2" valueReference="109" description="Side propeller coefficient of omega2|omega2|" causality="parameter" variability="fixed">
      <Real unit="N.m/MU2" start="0.268" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="b2" valueReference="110" description="Side propeller coefficient of omega2" causality="parameter" variability="fixed">
      <Real unit="N.m/MU" start="0.0408" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="K_G" valueReference="111" description="Gyroscopic coefficient [N.m.s/(rad.MU)]" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0368" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="K_c" valueReference="112" description="Centrifugal coefficient" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0032" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="K" valueReference="113" description="Static gain of the main-motor reaction [N.m/MU]" causality="parameter" variability="fixed">
      <Real unit="N.m/MU" start="0.0352" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="T_z" valueReference="114" description="Zero time constant of the reaction filter" causality="parameter" variability="fixed">
      <Real unit="s" start="2.7" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="T_p" valueReference="115" description="Pole time constant of the reaction filter" causality="parameter" variability="fixed">
      <Real unit="s" start="0.75" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="T1" valueReference="116" description="Main motor time constant (critically damped 2nd order)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.1" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="T2" valueReference="117" description="Side motor time constant (critically damped 2nd order)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.25" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="psi_min" valueReference="118" description="Lower elevation stop" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="-0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="psi_max" valueReference="119" description="Upper elevation stop" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="phi_min" valueReference="120" description="Azimuth stop (negative side)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="-2.2689280275926285"/>
    </ScalarVariable>
    <ScalarVariable name="phi_max" valueReference="121" description="Azimuth stop (positive side)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="2.2689280275926285"/>
    </ScalarVariable>
    <ScalarVariable name="psi0" valueReference="122" description="Initial elevation" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="-0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="phi0" valueReference="123" description="Initial azimuth" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="K_psi" valueReference="124" description="Elevation encoder resolution (0.167 deg per count)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.0029146998508305304" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="K_phi" valueReference="125" description="Azimuth encoder resolution (0.176 deg per count)" causality="parameter" variability="fixed">
      <Real unit="rad" displayUnit="deg" start="0.00307177948351002" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="solver_step" valueReference="126" description="Fixed step of the internal Co-Simulation integrator (RK4 on the grid t0 + n h; events located exactly), at most 0.1 s, the motors' time constant" causality="parameter" variability="fixed">
      <Real unit="s" start="0.001" min="0" max="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="quantize" valueReference="0" description="Round psi and phi to encoder counts (K_psi, K_phi), zero at psi_min" causality="parameter" variability="fixed">
      <Boolean start="false"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies="1"/>
    </Outputs>
    <Derivatives>
      <Unknown index="6"/>
      <Unknown index="17"/>
      <Unknown index="8"/>
      <Unknown index="18"/>
      <Unknown index="10"/>
      <Unknown index="19"/>
      <Unknown index="12"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
    </Derivatives>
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
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
