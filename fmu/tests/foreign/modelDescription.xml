<?xml version="1.0" encoding="UTF-8"?>
<!-- The foreign test FMU (lag.c): tau·dy/dt = k·u − y, stepped exactly with u held. -->
<fmiModelDescription fmiVersion="2.0" modelName="lag" guid="{percussim-test-lag-1}"
    numberOfEventIndicators="0" generationTool="a C file in percussim's tests">
  <CoSimulation modelIdentifier="lag" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="s"><BaseUnit s="1"/></Unit></UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="0.1" stepSize="1e-4"/>
  <ModelVariables>
    <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed" initial="exact" description="gain"><Real start="2.0"/></ScalarVariable>
    <ScalarVariable name="tau" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="time constant"><Real start="0.01" unit="s"/></ScalarVariable>
    <ScalarVariable name="y0" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="start output"><Real start="0.0"/></ScalarVariable>
    <ScalarVariable name="fail_after" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="doStep fails from this time on with fmi2Error (a negative time: with fmi2Fatal from its magnitude on; 0: never)"><Real start="0.0" unit="s"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="4" causality="input" variability="continuous" description="input"><Real start="1.0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="5" causality="output" variability="continuous" initial="exact" description="output"><Real start="0.0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="6"/></Outputs>
  </ModelStructure>
</fmiModelDescription>
