<?xml version="1.0" encoding="UTF-8"?>
<!-- arterial5 lane-to-lane connections (all of them are explicit).
     Arterial approaches (3 lanes): lane 0 = through + right, lane 1 = through, lane 2 = left pocket.
     Side approaches: J1 lane 0 = through + right, lane 1 = left only (protected left phase);
                      J2 lane 0 = through + right, lane 1 = through + left;
                      J3-J5 single shared lane (right, through, permissive left).
     No U-turns. -->
<connections>

    <!-- ===== J1 ===== -->
    <!-- left-turn pocket openings -->
    <connection from="W_J1W" to="J1W_J1" fromLane="0" toLane="0"/>
    <connection from="W_J1W" to="J1W_J1" fromLane="1" toLane="1"/>
    <connection from="W_J1W" to="J1W_J1" fromLane="1" toLane="2"/>
    <connection from="J2_J1E" to="J1E_J1" fromLane="0" toLane="0"/>
    <connection from="J2_J1E" to="J1E_J1" fromLane="1" toLane="1"/>
    <connection from="J2_J1E" to="J1E_J1" fromLane="1" toLane="2"/>
    <!-- eastbound approach -->
    <connection from="J1W_J1" to="J1_J1S" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J1W_J1" to="J1_J2W" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J1W_J1" to="J1_J2W" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J1W_J1" to="J1_J1N" fromLane="2" toLane="1"/> <!-- left -->
    <!-- westbound approach -->
    <connection from="J1E_J1" to="J1_J1N" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J1E_J1" to="J1_W" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J1E_J1" to="J1_W" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J1E_J1" to="J1_J1S" fromLane="2" toLane="1"/> <!-- left -->
    <!-- northbound side approach -->
    <connection from="J1S_J1" to="J1_J2W" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J1S_J1" to="J1_J1N" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J1S_J1" to="J1_W" fromLane="1" toLane="1"/> <!-- left -->
    <!-- southbound side approach -->
    <connection from="J1N_J1" to="J1_W" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J1N_J1" to="J1_J1S" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J1N_J1" to="J1_J2W" fromLane="1" toLane="1"/> <!-- left -->

    <!-- ===== J2 ===== -->
    <!-- left-turn pocket openings -->
    <connection from="J1_J2W" to="J2W_J2" fromLane="0" toLane="0"/>
    <connection from="J1_J2W" to="J2W_J2" fromLane="1" toLane="1"/>
    <connection from="J1_J2W" to="J2W_J2" fromLane="1" toLane="2"/>
    <connection from="J3_J2E" to="J2E_J2" fromLane="0" toLane="0"/>
    <connection from="J3_J2E" to="J2E_J2" fromLane="1" toLane="1"/>
    <connection from="J3_J2E" to="J2E_J2" fromLane="1" toLane="2"/>
    <!-- eastbound approach -->
    <connection from="J2W_J2" to="J2_J2S" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J2W_J2" to="J2_J3W" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J2W_J2" to="J2_J3W" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J2W_J2" to="J2_J2N" fromLane="2" toLane="1"/> <!-- left -->
    <!-- westbound approach -->
    <connection from="J2E_J2" to="J2_J2N" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J2E_J2" to="J2_J1E" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J2E_J2" to="J2_J1E" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J2E_J2" to="J2_J2S" fromLane="2" toLane="1"/> <!-- left -->
    <!-- northbound side approach -->
    <connection from="J2S_J2" to="J2_J3W" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J2S_J2" to="J2_J2N" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J2S_J2" to="J2_J2N" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J2S_J2" to="J2_J1E" fromLane="1" toLane="1"/> <!-- left -->
    <!-- southbound side approach -->
    <connection from="J2N_J2" to="J2_J1E" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J2N_J2" to="J2_J2S" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J2N_J2" to="J2_J2S" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J2N_J2" to="J2_J3W" fromLane="1" toLane="1"/> <!-- left -->

    <!-- ===== J3 ===== -->
    <!-- left-turn pocket openings -->
    <connection from="J2_J3W" to="J3W_J3" fromLane="0" toLane="0"/>
    <connection from="J2_J3W" to="J3W_J3" fromLane="1" toLane="1"/>
    <connection from="J2_J3W" to="J3W_J3" fromLane="1" toLane="2"/>
    <connection from="J4_J3E" to="J3E_J3" fromLane="0" toLane="0"/>
    <connection from="J4_J3E" to="J3E_J3" fromLane="1" toLane="1"/>
    <connection from="J4_J3E" to="J3E_J3" fromLane="1" toLane="2"/>
    <!-- eastbound approach -->
    <connection from="J3W_J3" to="J3_J3S" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J3W_J3" to="J3_J4W" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J3W_J3" to="J3_J4W" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J3W_J3" to="J3_J3N" fromLane="2" toLane="0"/> <!-- left -->
    <!-- westbound approach -->
    <connection from="J3E_J3" to="J3_J3N" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J3E_J3" to="J3_J2E" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J3E_J3" to="J3_J2E" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J3E_J3" to="J3_J3S" fromLane="2" toLane="0"/> <!-- left -->
    <!-- northbound side approach -->
    <connection from="J3S_J3" to="J3_J4W" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J3S_J3" to="J3_J3N" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J3S_J3" to="J3_J2E" fromLane="0" toLane="1"/> <!-- left -->
    <!-- southbound side approach -->
    <connection from="J3N_J3" to="J3_J2E" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J3N_J3" to="J3_J3S" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J3N_J3" to="J3_J4W" fromLane="0" toLane="1"/> <!-- left -->

    <!-- ===== J4 ===== -->
    <!-- left-turn pocket openings -->
    <connection from="J3_J4W" to="J4W_J4" fromLane="0" toLane="0"/>
    <connection from="J3_J4W" to="J4W_J4" fromLane="1" toLane="1"/>
    <connection from="J3_J4W" to="J4W_J4" fromLane="1" toLane="2"/>
    <connection from="J5_J4E" to="J4E_J4" fromLane="0" toLane="0"/>
    <connection from="J5_J4E" to="J4E_J4" fromLane="1" toLane="1"/>
    <connection from="J5_J4E" to="J4E_J4" fromLane="1" toLane="2"/>
    <!-- eastbound approach -->
    <connection from="J4W_J4" to="J4_J4S" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J4W_J4" to="J4_J5W" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J4W_J4" to="J4_J5W" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J4W_J4" to="J4_J4N" fromLane="2" toLane="0"/> <!-- left -->
    <!-- westbound approach -->
    <connection from="J4E_J4" to="J4_J4N" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J4E_J4" to="J4_J3E" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J4E_J4" to="J4_J3E" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J4E_J4" to="J4_J4S" fromLane="2" toLane="0"/> <!-- left -->
    <!-- northbound side approach -->
    <connection from="J4S_J4" to="J4_J5W" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J4S_J4" to="J4_J4N" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J4S_J4" to="J4_J3E" fromLane="0" toLane="1"/> <!-- left -->
    <!-- southbound side approach -->
    <connection from="J4N_J4" to="J4_J3E" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J4N_J4" to="J4_J4S" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J4N_J4" to="J4_J5W" fromLane="0" toLane="1"/> <!-- left -->

    <!-- ===== J5 ===== -->
    <!-- left-turn pocket openings -->
    <connection from="J4_J5W" to="J5W_J5" fromLane="0" toLane="0"/>
    <connection from="J4_J5W" to="J5W_J5" fromLane="1" toLane="1"/>
    <connection from="J4_J5W" to="J5W_J5" fromLane="1" toLane="2"/>
    <connection from="E_J5E" to="J5E_J5" fromLane="0" toLane="0"/>
    <connection from="E_J5E" to="J5E_J5" fromLane="1" toLane="1"/>
    <connection from="E_J5E" to="J5E_J5" fromLane="1" toLane="2"/>
    <!-- eastbound approach -->
    <connection from="J5W_J5" to="J5_J5S" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J5W_J5" to="J5_E" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J5W_J5" to="J5_E" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J5W_J5" to="J5_J5N" fromLane="2" toLane="0"/> <!-- left -->
    <!-- westbound approach -->
    <connection from="J5E_J5" to="J5_J5N" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J5E_J5" to="J5_J4E" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J5E_J5" to="J5_J4E" fromLane="1" toLane="1"/> <!-- through -->
    <connection from="J5E_J5" to="J5_J5S" fromLane="2" toLane="0"/> <!-- left -->
    <!-- northbound side approach -->
    <connection from="J5S_J5" to="J5_E" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J5S_J5" to="J5_J5N" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J5S_J5" to="J5_J4E" fromLane="0" toLane="1"/> <!-- left -->
    <!-- southbound side approach -->
    <connection from="J5N_J5" to="J5_J4E" fromLane="0" toLane="0"/> <!-- right -->
    <connection from="J5N_J5" to="J5_J5S" fromLane="0" toLane="0"/> <!-- through -->
    <connection from="J5N_J5" to="J5_E" fromLane="0" toLane="1"/> <!-- left -->
</connections>
