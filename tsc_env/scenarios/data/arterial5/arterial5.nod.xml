<?xml version="1.0" encoding="UTF-8"?>
<!-- arterial5 nodes: a five-intersection east-west arterial (J1..J5, west to east),
     spacing 300/250/350/250 m, side streets 200 m north/south of every intersection.
     Jk   = signalized intersection k (traffic light id "Jk")
     JkW/JkE = start of the left-turn pocket on the eastbound/westbound approach to Jk
     JkN/JkS = side-street fringe node north/south of Jk
     W, E = arterial fringe nodes (west of J1, east of J5) -->
<nodes>
    <!-- arterial fringe -->
    <node id="W"   x="-250.0" y="0.0" type="priority"/>
    <node id="E"   x="1400.0" y="0.0" type="priority"/>

    <!-- signalized intersections -->
    <node id="J1"  x="0.0"    y="0.0" type="traffic_light" tl="J1"/>
    <node id="J2"  x="300.0"  y="0.0" type="traffic_light" tl="J2"/>
    <node id="J3"  x="550.0"  y="0.0" type="traffic_light" tl="J3"/>
    <node id="J4"  x="900.0"  y="0.0" type="traffic_light" tl="J4"/>
    <node id="J5"  x="1150.0" y="0.0" type="traffic_light" tl="J5"/>

    <!-- left-turn pocket starts (pocket 90 m at J1, 75 m at J2, 60 m at J3-J5) -->
    <node id="J1W" x="-90.0"  y="0.0" type="priority"/>
    <node id="J1E" x="90.0"   y="0.0" type="priority"/>
    <node id="J2W" x="225.0"  y="0.0" type="priority"/>
    <node id="J2E" x="375.0"  y="0.0" type="priority"/>
    <node id="J3W" x="490.0"  y="0.0" type="priority"/>
    <node id="J3E" x="610.0"  y="0.0" type="priority"/>
    <node id="J4W" x="840.0"  y="0.0" type="priority"/>
    <node id="J4E" x="960.0"  y="0.0" type="priority"/>
    <node id="J5W" x="1090.0" y="0.0" type="priority"/>
    <node id="J5E" x="1210.0" y="0.0" type="priority"/>

    <!-- side-street fringe -->
    <node id="J1N" x="0.0"    y="200.0"  type="priority"/>
    <node id="J1S" x="0.0"    y="-200.0" type="priority"/>
    <node id="J2N" x="300.0"  y="200.0"  type="priority"/>
    <node id="J2S" x="300.0"  y="-200.0" type="priority"/>
    <node id="J3N" x="550.0"  y="200.0"  type="priority"/>
    <node id="J3S" x="550.0"  y="-200.0" type="priority"/>
    <node id="J4N" x="900.0"  y="200.0"  type="priority"/>
    <node id="J4S" x="900.0"  y="-200.0" type="priority"/>
    <node id="J5N" x="1150.0" y="200.0"  type="priority"/>
    <node id="J5S" x="1150.0" y="-200.0" type="priority"/>
</nodes>
