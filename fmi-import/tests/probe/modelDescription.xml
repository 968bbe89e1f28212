<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Probe" guid="{probe-guid-1}"
  description="decay with reset: test model of fmi-import" generationTool="hand-written"
  numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="probe"/>
  <CoSimulation modelIdentifier="probe" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="1/s"><BaseUnit s="-1"/></Unit></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" tolerance="1e-8" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" initial="exact">
      <Real start="1"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="1">
      <Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input">
      <Real start="0"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed">
      <Real start="1" unit="1/s"/></ScalarVariable>
    <ScalarVariable name="level" valueReference="4" causality="parameter" variability="fixed">
      <Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="x_reset" valueReference="5" causality="parameter" variability="fixed">
      <Real start="1"/></ScalarVariable>
    <ScalarVariable name="t_event" valueReference="6" causality="parameter" variability="fixed">
      <Real start="0.25"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="7" causality="parameter" variability="fixed">
      <Real start="1"/></ScalarVariable>
    <ScalarVariable name="crossings" valueReference="0" causality="output" variability="discrete">
      <Integer/></ScalarVariable>
    <ScalarVariable name="fail" valueReference="1" causality="parameter" variability="fixed">
      <Integer start="0"/></ScalarVariable>
    <ScalarVariable name="ticked" valueReference="0" causality="output" variability="discrete">
      <Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1"/><Unknown index="9"/><Unknown index="11"/></Outputs>
    <Derivatives><Unknown index="2"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>
