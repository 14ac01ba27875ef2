<?xml version="1.0" encoding="UTF-8"?>
<!-- arterial5 edges. Edge id = "<from node>_<to node>".
     Arterial: 2 lanes per direction, 50 km/h (13.89 m/s); the last 60-90 m before each
     intersection ("JkW_Jk" eastbound, "JkE_Jk" westbound) is 3 lanes, lane 2 = left-turn pocket.
     Side streets: 40 km/h (11.11 m/s); 2 lanes each way at J1 and J2, 1 lane at J3-J5. -->
<edges>
    <!-- arterial, eastbound -->
    <edge id="W_J1W" from="W" to="J1W" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J1W_J1" from="J1W" to="J1" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J1_J2W" from="J1" to="J2W" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J2W_J2" from="J2W" to="J2" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J2_J3W" from="J2" to="J3W" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J3W_J3" from="J3W" to="J3" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J3_J4W" from="J3" to="J4W" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J4W_J4" from="J4W" to="J4" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J4_J5W" from="J4" to="J5W" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J5W_J5" from="J5W" to="J5" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J5_E" from="J5" to="E" numLanes="2" speed="13.89" priority="3"/>
    <!-- arterial, westbound -->
    <edge id="E_J5E" from="E" to="J5E" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J5E_J5" from="J5E" to="J5" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J5_J4E" from="J5" to="J4E" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J4E_J4" from="J4E" to="J4" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J4_J3E" from="J4" to="J3E" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J3E_J3" from="J3E" to="J3" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J3_J2E" from="J3" to="J2E" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J2E_J2" from="J2E" to="J2" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J2_J1E" from="J2" to="J1E" numLanes="2" speed="13.89" priority="3"/>
    <edge id="J1E_J1" from="J1E" to="J1" numLanes="3" speed="13.89" priority="3"/>
    <edge id="J1_W" from="J1" to="W" numLanes="2" speed="13.89" priority="3"/>
    <!-- side streets (in = towards the arterial, out = away from it) -->
    <edge id="J1N_J1" from="J1N" to="J1" numLanes="2" speed="11.11" priority="1"/>
    <edge id="J1_J1N" from="J1" to="J1N" numLanes="2" speed="11.11" priority="1"/>
    <edge id="J1S_J1" from="J1S" to="J1" numLanes="2" speed="11.11" priority="1"/>
    <edge id="J1_J1S" from="J1" to="J1S" numLanes="2" speed="11.11" priority="1"/>
    <edge id="J2N_J2" from="J2N" to="J2" numLanes="2" speed="11.11" priority="1"/>
    <edge id="J2_J2N" from="J2" to="J2N" numLanes="2" speed="11.11" priority="1"/>
    <edge id="J2S_J2" from="J2S" to="J2" numLanes="2" speed="11.11" priority="1"/>
    <edge id="J2_J2S" from="J2" to="J2S" numLanes="2" speed="11.11" priority="1"/>
    <edge id="J3N_J3" from="J3N" to="J3" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J3_J3N" from="J3" to="J3N" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J3S_J3" from="J3S" to="J3" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J3_J3S" from="J3" to="J3S" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J4N_J4" from="J4N" to="J4" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J4_J4N" from="J4" to="J4N" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J4S_J4" from="J4S" to="J4" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J4_J4S" from="J4" to="J4S" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J5N_J5" from="J5N" to="J5" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J5_J5N" from="J5" to="J5N" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J5S_J5" from="J5S" to="J5" numLanes="1" speed="11.11" priority="1"/>
    <edge id="J5_J5S" from="J5" to="J5S" numLanes="1" speed="11.11" priority="1"/>
</edges>
