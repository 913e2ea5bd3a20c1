<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="single_track"
  guid="{5e1c1a8e-7f0b-4d5a-9c1e-3a6b2f7d9e41}"
  description="Linear single-track (bicycle) model of lateral vehicle dynamics: states side-slip angle and yaw rate"
  author="vdspec"
  version="1.0"
  copyright="vdspec contributors"
  license="MIT"
  generationTool="vdspec hand-written C"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <ModelExchange
    modelIdentifier="single_track"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <CoSimulation
    modelIdentifier="single_track"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/></Unit>
    <Unit name="rad/s2"><BaseUnit s="-2" rad="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="N/rad"><BaseUnit kg="1" m="1" s="-2" rad="-1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="errors: invalid calls, invalid parameters, non-finite values"/>
    <Category name="logStatusWarning" description="warnings"/>
    <Category name="logCalls" description="every FMI function call"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="5" stepSize="0.001"/>

  <ModelVariables>
    <!-- index 1 --> <ScalarVariable name="swa" valueReference="0" causality="input" variability="continuous"
      description="steering-wheel angle at the hand wheel (road-wheel angle = swa / steering_ratio)">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <!-- index 2 --> <ScalarVariable name="vx" valueReference="1" causality="input" variability="continuous"
      description="longitudinal velocity; below v_min the model is at rest (state derivatives zero)">
      <Real unit="m/s" start="20"/>
    </ScalarVariable>
    <!-- index 3 --> <ScalarVariable name="r" valueReference="2" causality="output" variability="continuous" initial="exact"
      description="yaw rate (state)">
      <Real unit="rad/s" start="0"/>
    </ScalarVariable>
    <!-- index 4 --> <ScalarVariable name="ay" valueReference="3" causality="output" variability="continuous" initial="calculated"
      description="lateral acceleration at the centre of gravity, vx*(der(beta) + r) = (Fyf + Fyr)/m">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- index 5 --> <ScalarVariable name="beta" valueReference="4" causality="output" variability="continuous" initial="exact"
      description="side-slip angle at the centre of gravity (state)">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <!-- index 6 --> <ScalarVariable name="der(beta)" valueReference="5" causality="local" variability="continuous" initial="calculated"
      description="time derivative of the side-slip angle">
      <Real unit="rad/s" derivative="5"/>
    </ScalarVariable>
    <!-- index 7 --> <ScalarVariable name="der(r)" valueReference="6" causality="local" variability="continuous" initial="calculated"
      description="yaw acceleration">
      <Real unit="rad/s2" derivative="3"/>
    </ScalarVariable>
    <!-- index 8 --> <ScalarVariable name="m" valueReference="7" causality="parameter" variability="fixed" initial="exact"
      description="vehicle mass">
      <Real unit="kg" start="1300" min="1e-6"/>
    </ScalarVariable>
    <!-- index 9 --> <ScalarVariable name="Iz" valueReference="8" causality="parameter" variability="fixed" initial="exact"
      description="yaw moment of inertia about the centre of gravity">
      <Real unit="kg.m2" start="2000" min="1e-6"/>
    </ScalarVariable>
    <!-- index 10 --> <ScalarVariable name="lf" valueReference="9" causality="parameter" variability="fixed" initial="exact"
      description="distance centre of gravity to front axle">
      <Real unit="m" start="1.05" min="0"/>
    </ScalarVariable>
    <!-- index 11 --> <ScalarVariable name="lr" valueReference="10" causality="parameter" variability="fixed" initial="exact"
      description="distance centre of gravity to rear axle">
      <Real unit="m" start="1.55" min="0"/>
    </ScalarVariable>
    <!-- index 12 --> <ScalarVariable name="cf" valueReference="11" causality="parameter" variability="fixed" initial="exact"
      description="front axle cornering stiffness (both tyres)">
      <Real unit="N/rad" start="90000" min="1e-6"/>
    </ScalarVariable>
    <!-- index 13 --> <ScalarVariable name="cr" valueReference="12" causality="parameter" variability="fixed" initial="exact"
      description="rear axle cornering stiffness (both tyres)">
      <Real unit="N/rad" start="100000" min="1e-6"/>
    </ScalarVariable>
    <!-- index 14 --> <ScalarVariable name="steering_ratio" valueReference="13" causality="parameter" variability="fixed" initial="exact"
      description="overall steering ratio, steering-wheel angle / road-wheel angle">
      <Real unit="1" start="16" min="1e-6"/>
    </ScalarVariable>
    <!-- index 15 --> <ScalarVariable name="v_min" valueReference="14" causality="parameter" variability="fixed" initial="exact"
      description="speed below which the model is at rest (state derivatives zero)">
      <Real unit="m/s" start="1" min="1e-6"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
    </Outputs>
    <Derivatives>
      <Unknown index="6"/>
      <Unknown index="7"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
