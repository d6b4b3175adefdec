<?xml version="1.0" encoding="utf-8"?>
<!-- deckmotion.fmu drives touchdown.fmu's deck inputs one to one (docs/deck-landing.md); the
     FMUs sit beside this file. Same system as SystemStructure.ssd. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.001</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="deck" source="deckmotion.fmu" stepSize="0.001">
      <InitialValues>
        <InitialValue variable="sea.Hs"><Real value="1.88"/></InitialValue>
        <InitialValue variable="sea.Tp"><Real value="8.8"/></InitialValue>
        <InitialValue variable="sea.heading"><Real value="90"/></InitialValue>
        <InitialValue variable="seed"><Integer value="1"/></InitialValue>
        <InitialValue variable="time.offset"><Real value="0"/></InitialValue>
        <InitialValue variable="ramp"><Real value="20"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="lander" source="touchdown.fmu" stepSize="0.001">
      <InitialValues>
        <InitialValue variable="case"><Integer value="1"/></InitialValue>
        <InitialValue variable="modes"><Integer value="0"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="deck" name="deck.x"/>
      <Variable simulator="lander" name="deck.x"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.y"/>
      <Variable simulator="lander" name="deck.y"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.z"/>
      <Variable simulator="lander" name="deck.z"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.roll"/>
      <Variable simulator="lander" name="deck.roll"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.pitch"/>
      <Variable simulator="lander" name="deck.pitch"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.yaw"/>
      <Variable simulator="lander" name="deck.yaw"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.vx"/>
      <Variable simulator="lander" name="deck.vx"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.vy"/>
      <Variable simulator="lander" name="deck.vy"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.vz"/>
      <Variable simulator="lander" name="deck.vz"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.wx"/>
      <Variable simulator="lander" name="deck.wx"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.wy"/>
      <Variable simulator="lander" name="deck.wy"/>
    </VariableConnection>
    <VariableConnection>
      <Variable simulator="deck" name="deck.wz"/>
      <Variable simulator="lander" name="deck.wz"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
