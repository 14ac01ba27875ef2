<?xml version="1.0" encoding="UTF-8"?>
<!-- arterial5 demand: evening rush 17:25-18:00 (62700-64800 s; 62700-63000 is warm-up).
     Poisson arrivals (period="exp(rate)", rate in veh/s), so the SUMO seed changes the arrivals.
     Origin-destination flows between the arterial ends (W, E) and the side streets (JkN, JkS);
     SUMO routes each vehicle on insertion (on this tree-like network the path is unique).
     Base demand 3810 veh/h, scaled per slice by 0.85 / 0.95 / 1.05 / 1.00.
     Vehicle mix: 92 % cars, 5 % trucks, 3 % buses. -->
<!-- base OD demand (veh/h, before the slice factor):
     W->E 800  E->W 560  W->J1N 55  W->J1S 55  W->J2N 45  W->J2S 40
     W->J3N 30  W->J3S 30  W->J4N 30  W->J4S 25  W->J5N 35  W->J5S 35
     E->J5N 45  E->J5S 45  E->J4N 25  E->J4S 25  E->J3N 25  E->J3S 25
     E->J2N 35  E->J2S 35  E->J1N 50  E->J1S 50  J1N->E 90  J1N->W 65
     J1S->E 90  J1S->W 65  J1N->J1S 120  J1S->J1N 120  J2N->E 65  J2N->W 45
     J2S->E 65  J2S->W 45  J2N->J2S 90  J2S->J2N 90  J3N->E 40  J3N->W 30
     J3S->E 40  J3S->W 30  J3N->J3S 50  J3S->J3N 50  J4N->E 40  J4N->W 30
     J4S->E 40  J4S->W 30  J4N->J4S 50  J4S->J4N 50  J5N->E 50  J5N->W 40
     J5S->E 50  J5S->W 40  J5N->J5S 50  J5S->J5N 50
     flow id = <slice>_<origin>_<destination> -->
<routes>
    <vTypeDistribution id="mix">
        <vType id="car" vClass="passenger" length="5.0" minGap="2.5" accel="2.6" decel="4.5" sigma="0.5" probability="0.92"/>
        <vType id="truck" vClass="truck" length="12.0" minGap="3.0" accel="1.3" decel="4.0" sigma="0.5" maxSpeed="25" probability="0.05"/>
        <vType id="bus" vClass="bus" length="12.0" minGap="3.0" accel="1.2" decel="4.0" sigma="0.5" maxSpeed="20" probability="0.03"/>
    </vTypeDistribution>

    <!-- slice s0: 17:25-17:30 warm-up, x0.85 -->
    <flow id="s0_W_E" type="mix" begin="62700" end="63000" period="exp(0.18889)" from="W_J1W" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_E_W" type="mix" begin="62700" end="63000" period="exp(0.13222)" from="E_J5E" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J1N" type="mix" begin="62700" end="63000" period="exp(0.01299)" from="W_J1W" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J1S" type="mix" begin="62700" end="63000" period="exp(0.01299)" from="W_J1W" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J2N" type="mix" begin="62700" end="63000" period="exp(0.01063)" from="W_J1W" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J2S" type="mix" begin="62700" end="63000" period="exp(0.00944)" from="W_J1W" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J3N" type="mix" begin="62700" end="63000" period="exp(0.00708)" from="W_J1W" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J3S" type="mix" begin="62700" end="63000" period="exp(0.00708)" from="W_J1W" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J4N" type="mix" begin="62700" end="63000" period="exp(0.00708)" from="W_J1W" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J4S" type="mix" begin="62700" end="63000" period="exp(0.00590)" from="W_J1W" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J5N" type="mix" begin="62700" end="63000" period="exp(0.00826)" from="W_J1W" to="J5_J5N" departLane="best" departSpeed="max"/>
    <flow id="s0_W_J5S" type="mix" begin="62700" end="63000" period="exp(0.00826)" from="W_J1W" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J5N" type="mix" begin="62700" end="63000" period="exp(0.01063)" from="E_J5E" to="J5_J5N" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J5S" type="mix" begin="62700" end="63000" period="exp(0.01063)" from="E_J5E" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J4N" type="mix" begin="62700" end="63000" period="exp(0.00590)" from="E_J5E" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J4S" type="mix" begin="62700" end="63000" period="exp(0.00590)" from="E_J5E" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J3N" type="mix" begin="62700" end="63000" period="exp(0.00590)" from="E_J5E" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J3S" type="mix" begin="62700" end="63000" period="exp(0.00590)" from="E_J5E" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J2N" type="mix" begin="62700" end="63000" period="exp(0.00826)" from="E_J5E" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J2S" type="mix" begin="62700" end="63000" period="exp(0.00826)" from="E_J5E" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J1N" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="E_J5E" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s0_E_J1S" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="E_J5E" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s0_J1N_E" type="mix" begin="62700" end="63000" period="exp(0.02125)" from="J1N_J1" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J1N_W" type="mix" begin="62700" end="63000" period="exp(0.01535)" from="J1N_J1" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J1S_E" type="mix" begin="62700" end="63000" period="exp(0.02125)" from="J1S_J1" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J1S_W" type="mix" begin="62700" end="63000" period="exp(0.01535)" from="J1S_J1" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J1N_J1S" type="mix" begin="62700" end="63000" period="exp(0.02833)" from="J1N_J1" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s0_J1S_J1N" type="mix" begin="62700" end="63000" period="exp(0.02833)" from="J1S_J1" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s0_J2N_E" type="mix" begin="62700" end="63000" period="exp(0.01535)" from="J2N_J2" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J2N_W" type="mix" begin="62700" end="63000" period="exp(0.01063)" from="J2N_J2" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J2S_E" type="mix" begin="62700" end="63000" period="exp(0.01535)" from="J2S_J2" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J2S_W" type="mix" begin="62700" end="63000" period="exp(0.01063)" from="J2S_J2" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J2N_J2S" type="mix" begin="62700" end="63000" period="exp(0.02125)" from="J2N_J2" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s0_J2S_J2N" type="mix" begin="62700" end="63000" period="exp(0.02125)" from="J2S_J2" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s0_J3N_E" type="mix" begin="62700" end="63000" period="exp(0.00944)" from="J3N_J3" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J3N_W" type="mix" begin="62700" end="63000" period="exp(0.00708)" from="J3N_J3" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J3S_E" type="mix" begin="62700" end="63000" period="exp(0.00944)" from="J3S_J3" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J3S_W" type="mix" begin="62700" end="63000" period="exp(0.00708)" from="J3S_J3" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J3N_J3S" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="J3N_J3" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s0_J3S_J3N" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="J3S_J3" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s0_J4N_E" type="mix" begin="62700" end="63000" period="exp(0.00944)" from="J4N_J4" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J4N_W" type="mix" begin="62700" end="63000" period="exp(0.00708)" from="J4N_J4" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J4S_E" type="mix" begin="62700" end="63000" period="exp(0.00944)" from="J4S_J4" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J4S_W" type="mix" begin="62700" end="63000" period="exp(0.00708)" from="J4S_J4" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J4N_J4S" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="J4N_J4" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s0_J4S_J4N" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="J4S_J4" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s0_J5N_E" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="J5N_J5" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J5N_W" type="mix" begin="62700" end="63000" period="exp(0.00944)" from="J5N_J5" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J5S_E" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="J5S_J5" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s0_J5S_W" type="mix" begin="62700" end="63000" period="exp(0.00944)" from="J5S_J5" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s0_J5N_J5S" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="J5N_J5" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s0_J5S_J5N" type="mix" begin="62700" end="63000" period="exp(0.01181)" from="J5S_J5" to="J5_J5N" departLane="best" departSpeed="max"/>

    <!-- slice s1: 17:30-17:40, x0.95 -->
    <flow id="s1_W_E" type="mix" begin="63000" end="63600" period="exp(0.21111)" from="W_J1W" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_E_W" type="mix" begin="63000" end="63600" period="exp(0.14778)" from="E_J5E" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J1N" type="mix" begin="63000" end="63600" period="exp(0.01451)" from="W_J1W" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J1S" type="mix" begin="63000" end="63600" period="exp(0.01451)" from="W_J1W" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J2N" type="mix" begin="63000" end="63600" period="exp(0.01188)" from="W_J1W" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J2S" type="mix" begin="63000" end="63600" period="exp(0.01056)" from="W_J1W" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J3N" type="mix" begin="63000" end="63600" period="exp(0.00792)" from="W_J1W" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J3S" type="mix" begin="63000" end="63600" period="exp(0.00792)" from="W_J1W" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J4N" type="mix" begin="63000" end="63600" period="exp(0.00792)" from="W_J1W" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J4S" type="mix" begin="63000" end="63600" period="exp(0.00660)" from="W_J1W" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J5N" type="mix" begin="63000" end="63600" period="exp(0.00924)" from="W_J1W" to="J5_J5N" departLane="best" departSpeed="max"/>
    <flow id="s1_W_J5S" type="mix" begin="63000" end="63600" period="exp(0.00924)" from="W_J1W" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J5N" type="mix" begin="63000" end="63600" period="exp(0.01188)" from="E_J5E" to="J5_J5N" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J5S" type="mix" begin="63000" end="63600" period="exp(0.01188)" from="E_J5E" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J4N" type="mix" begin="63000" end="63600" period="exp(0.00660)" from="E_J5E" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J4S" type="mix" begin="63000" end="63600" period="exp(0.00660)" from="E_J5E" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J3N" type="mix" begin="63000" end="63600" period="exp(0.00660)" from="E_J5E" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J3S" type="mix" begin="63000" end="63600" period="exp(0.00660)" from="E_J5E" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J2N" type="mix" begin="63000" end="63600" period="exp(0.00924)" from="E_J5E" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J2S" type="mix" begin="63000" end="63600" period="exp(0.00924)" from="E_J5E" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J1N" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="E_J5E" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s1_E_J1S" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="E_J5E" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s1_J1N_E" type="mix" begin="63000" end="63600" period="exp(0.02375)" from="J1N_J1" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J1N_W" type="mix" begin="63000" end="63600" period="exp(0.01715)" from="J1N_J1" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J1S_E" type="mix" begin="63000" end="63600" period="exp(0.02375)" from="J1S_J1" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J1S_W" type="mix" begin="63000" end="63600" period="exp(0.01715)" from="J1S_J1" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J1N_J1S" type="mix" begin="63000" end="63600" period="exp(0.03167)" from="J1N_J1" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s1_J1S_J1N" type="mix" begin="63000" end="63600" period="exp(0.03167)" from="J1S_J1" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s1_J2N_E" type="mix" begin="63000" end="63600" period="exp(0.01715)" from="J2N_J2" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J2N_W" type="mix" begin="63000" end="63600" period="exp(0.01188)" from="J2N_J2" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J2S_E" type="mix" begin="63000" end="63600" period="exp(0.01715)" from="J2S_J2" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J2S_W" type="mix" begin="63000" end="63600" period="exp(0.01188)" from="J2S_J2" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J2N_J2S" type="mix" begin="63000" end="63600" period="exp(0.02375)" from="J2N_J2" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s1_J2S_J2N" type="mix" begin="63000" end="63600" period="exp(0.02375)" from="J2S_J2" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s1_J3N_E" type="mix" begin="63000" end="63600" period="exp(0.01056)" from="J3N_J3" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J3N_W" type="mix" begin="63000" end="63600" period="exp(0.00792)" from="J3N_J3" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J3S_E" type="mix" begin="63000" end="63600" period="exp(0.01056)" from="J3S_J3" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J3S_W" type="mix" begin="63000" end="63600" period="exp(0.00792)" from="J3S_J3" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J3N_J3S" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="J3N_J3" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s1_J3S_J3N" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="J3S_J3" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s1_J4N_E" type="mix" begin="63000" end="63600" period="exp(0.01056)" from="J4N_J4" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J4N_W" type="mix" begin="63000" end="63600" period="exp(0.00792)" from="J4N_J4" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J4S_E" type="mix" begin="63000" end="63600" period="exp(0.01056)" from="J4S_J4" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J4S_W" type="mix" begin="63000" end="63600" period="exp(0.00792)" from="J4S_J4" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J4N_J4S" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="J4N_J4" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s1_J4S_J4N" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="J4S_J4" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s1_J5N_E" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="J5N_J5" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J5N_W" type="mix" begin="63000" end="63600" period="exp(0.01056)" from="J5N_J5" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J5S_E" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="J5S_J5" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s1_J5S_W" type="mix" begin="63000" end="63600" period="exp(0.01056)" from="J5S_J5" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s1_J5N_J5S" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="J5N_J5" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s1_J5S_J5N" type="mix" begin="63000" end="63600" period="exp(0.01319)" from="J5S_J5" to="J5_J5N" departLane="best" departSpeed="max"/>

    <!-- slice s2: 17:40-17:50 peak, x1.05 -->
    <flow id="s2_W_E" type="mix" begin="63600" end="64200" period="exp(0.23333)" from="W_J1W" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_E_W" type="mix" begin="63600" end="64200" period="exp(0.16333)" from="E_J5E" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J1N" type="mix" begin="63600" end="64200" period="exp(0.01604)" from="W_J1W" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J1S" type="mix" begin="63600" end="64200" period="exp(0.01604)" from="W_J1W" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J2N" type="mix" begin="63600" end="64200" period="exp(0.01312)" from="W_J1W" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J2S" type="mix" begin="63600" end="64200" period="exp(0.01167)" from="W_J1W" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J3N" type="mix" begin="63600" end="64200" period="exp(0.00875)" from="W_J1W" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J3S" type="mix" begin="63600" end="64200" period="exp(0.00875)" from="W_J1W" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J4N" type="mix" begin="63600" end="64200" period="exp(0.00875)" from="W_J1W" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J4S" type="mix" begin="63600" end="64200" period="exp(0.00729)" from="W_J1W" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J5N" type="mix" begin="63600" end="64200" period="exp(0.01021)" from="W_J1W" to="J5_J5N" departLane="best" departSpeed="max"/>
    <flow id="s2_W_J5S" type="mix" begin="63600" end="64200" period="exp(0.01021)" from="W_J1W" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J5N" type="mix" begin="63600" end="64200" period="exp(0.01312)" from="E_J5E" to="J5_J5N" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J5S" type="mix" begin="63600" end="64200" period="exp(0.01312)" from="E_J5E" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J4N" type="mix" begin="63600" end="64200" period="exp(0.00729)" from="E_J5E" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J4S" type="mix" begin="63600" end="64200" period="exp(0.00729)" from="E_J5E" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J3N" type="mix" begin="63600" end="64200" period="exp(0.00729)" from="E_J5E" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J3S" type="mix" begin="63600" end="64200" period="exp(0.00729)" from="E_J5E" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J2N" type="mix" begin="63600" end="64200" period="exp(0.01021)" from="E_J5E" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J2S" type="mix" begin="63600" end="64200" period="exp(0.01021)" from="E_J5E" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J1N" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="E_J5E" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s2_E_J1S" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="E_J5E" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s2_J1N_E" type="mix" begin="63600" end="64200" period="exp(0.02625)" from="J1N_J1" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J1N_W" type="mix" begin="63600" end="64200" period="exp(0.01896)" from="J1N_J1" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J1S_E" type="mix" begin="63600" end="64200" period="exp(0.02625)" from="J1S_J1" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J1S_W" type="mix" begin="63600" end="64200" period="exp(0.01896)" from="J1S_J1" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J1N_J1S" type="mix" begin="63600" end="64200" period="exp(0.03500)" from="J1N_J1" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s2_J1S_J1N" type="mix" begin="63600" end="64200" period="exp(0.03500)" from="J1S_J1" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s2_J2N_E" type="mix" begin="63600" end="64200" period="exp(0.01896)" from="J2N_J2" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J2N_W" type="mix" begin="63600" end="64200" period="exp(0.01312)" from="J2N_J2" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J2S_E" type="mix" begin="63600" end="64200" period="exp(0.01896)" from="J2S_J2" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J2S_W" type="mix" begin="63600" end="64200" period="exp(0.01312)" from="J2S_J2" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J2N_J2S" type="mix" begin="63600" end="64200" period="exp(0.02625)" from="J2N_J2" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s2_J2S_J2N" type="mix" begin="63600" end="64200" period="exp(0.02625)" from="J2S_J2" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s2_J3N_E" type="mix" begin="63600" end="64200" period="exp(0.01167)" from="J3N_J3" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J3N_W" type="mix" begin="63600" end="64200" period="exp(0.00875)" from="J3N_J3" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J3S_E" type="mix" begin="63600" end="64200" period="exp(0.01167)" from="J3S_J3" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J3S_W" type="mix" begin="63600" end="64200" period="exp(0.00875)" from="J3S_J3" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J3N_J3S" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="J3N_J3" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s2_J3S_J3N" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="J3S_J3" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s2_J4N_E" type="mix" begin="63600" end="64200" period="exp(0.01167)" from="J4N_J4" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J4N_W" type="mix" begin="63600" end="64200" period="exp(0.00875)" from="J4N_J4" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J4S_E" type="mix" begin="63600" end="64200" period="exp(0.01167)" from="J4S_J4" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J4S_W" type="mix" begin="63600" end="64200" period="exp(0.00875)" from="J4S_J4" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J4N_J4S" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="J4N_J4" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s2_J4S_J4N" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="J4S_J4" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s2_J5N_E" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="J5N_J5" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J5N_W" type="mix" begin="63600" end="64200" period="exp(0.01167)" from="J5N_J5" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J5S_E" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="J5S_J5" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s2_J5S_W" type="mix" begin="63600" end="64200" period="exp(0.01167)" from="J5S_J5" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s2_J5N_J5S" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="J5N_J5" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s2_J5S_J5N" type="mix" begin="63600" end="64200" period="exp(0.01458)" from="J5S_J5" to="J5_J5N" departLane="best" departSpeed="max"/>

    <!-- slice s3: 17:50-18:00, x1.00 -->
    <flow id="s3_W_E" type="mix" begin="64200" end="64800" period="exp(0.22222)" from="W_J1W" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_E_W" type="mix" begin="64200" end="64800" period="exp(0.15556)" from="E_J5E" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J1N" type="mix" begin="64200" end="64800" period="exp(0.01528)" from="W_J1W" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J1S" type="mix" begin="64200" end="64800" period="exp(0.01528)" from="W_J1W" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J2N" type="mix" begin="64200" end="64800" period="exp(0.01250)" from="W_J1W" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J2S" type="mix" begin="64200" end="64800" period="exp(0.01111)" from="W_J1W" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J3N" type="mix" begin="64200" end="64800" period="exp(0.00833)" from="W_J1W" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J3S" type="mix" begin="64200" end="64800" period="exp(0.00833)" from="W_J1W" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J4N" type="mix" begin="64200" end="64800" period="exp(0.00833)" from="W_J1W" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J4S" type="mix" begin="64200" end="64800" period="exp(0.00694)" from="W_J1W" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J5N" type="mix" begin="64200" end="64800" period="exp(0.00972)" from="W_J1W" to="J5_J5N" departLane="best" departSpeed="max"/>
    <flow id="s3_W_J5S" type="mix" begin="64200" end="64800" period="exp(0.00972)" from="W_J1W" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J5N" type="mix" begin="64200" end="64800" period="exp(0.01250)" from="E_J5E" to="J5_J5N" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J5S" type="mix" begin="64200" end="64800" period="exp(0.01250)" from="E_J5E" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J4N" type="mix" begin="64200" end="64800" period="exp(0.00694)" from="E_J5E" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J4S" type="mix" begin="64200" end="64800" period="exp(0.00694)" from="E_J5E" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J3N" type="mix" begin="64200" end="64800" period="exp(0.00694)" from="E_J5E" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J3S" type="mix" begin="64200" end="64800" period="exp(0.00694)" from="E_J5E" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J2N" type="mix" begin="64200" end="64800" period="exp(0.00972)" from="E_J5E" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J2S" type="mix" begin="64200" end="64800" period="exp(0.00972)" from="E_J5E" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J1N" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="E_J5E" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s3_E_J1S" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="E_J5E" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s3_J1N_E" type="mix" begin="64200" end="64800" period="exp(0.02500)" from="J1N_J1" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J1N_W" type="mix" begin="64200" end="64800" period="exp(0.01806)" from="J1N_J1" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J1S_E" type="mix" begin="64200" end="64800" period="exp(0.02500)" from="J1S_J1" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J1S_W" type="mix" begin="64200" end="64800" period="exp(0.01806)" from="J1S_J1" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J1N_J1S" type="mix" begin="64200" end="64800" period="exp(0.03333)" from="J1N_J1" to="J1_J1S" departLane="best" departSpeed="max"/>
    <flow id="s3_J1S_J1N" type="mix" begin="64200" end="64800" period="exp(0.03333)" from="J1S_J1" to="J1_J1N" departLane="best" departSpeed="max"/>
    <flow id="s3_J2N_E" type="mix" begin="64200" end="64800" period="exp(0.01806)" from="J2N_J2" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J2N_W" type="mix" begin="64200" end="64800" period="exp(0.01250)" from="J2N_J2" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J2S_E" type="mix" begin="64200" end="64800" period="exp(0.01806)" from="J2S_J2" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J2S_W" type="mix" begin="64200" end="64800" period="exp(0.01250)" from="J2S_J2" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J2N_J2S" type="mix" begin="64200" end="64800" period="exp(0.02500)" from="J2N_J2" to="J2_J2S" departLane="best" departSpeed="max"/>
    <flow id="s3_J2S_J2N" type="mix" begin="64200" end="64800" period="exp(0.02500)" from="J2S_J2" to="J2_J2N" departLane="best" departSpeed="max"/>
    <flow id="s3_J3N_E" type="mix" begin="64200" end="64800" period="exp(0.01111)" from="J3N_J3" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J3N_W" type="mix" begin="64200" end="64800" period="exp(0.00833)" from="J3N_J3" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J3S_E" type="mix" begin="64200" end="64800" period="exp(0.01111)" from="J3S_J3" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J3S_W" type="mix" begin="64200" end="64800" period="exp(0.00833)" from="J3S_J3" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J3N_J3S" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="J3N_J3" to="J3_J3S" departLane="best" departSpeed="max"/>
    <flow id="s3_J3S_J3N" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="J3S_J3" to="J3_J3N" departLane="best" departSpeed="max"/>
    <flow id="s3_J4N_E" type="mix" begin="64200" end="64800" period="exp(0.01111)" from="J4N_J4" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J4N_W" type="mix" begin="64200" end="64800" period="exp(0.00833)" from="J4N_J4" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J4S_E" type="mix" begin="64200" end="64800" period="exp(0.01111)" from="J4S_J4" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J4S_W" type="mix" begin="64200" end="64800" period="exp(0.00833)" from="J4S_J4" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J4N_J4S" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="J4N_J4" to="J4_J4S" departLane="best" departSpeed="max"/>
    <flow id="s3_J4S_J4N" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="J4S_J4" to="J4_J4N" departLane="best" departSpeed="max"/>
    <flow id="s3_J5N_E" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="J5N_J5" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J5N_W" type="mix" begin="64200" end="64800" period="exp(0.01111)" from="J5N_J5" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J5S_E" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="J5S_J5" to="J5_E" departLane="best" departSpeed="max"/>
    <flow id="s3_J5S_W" type="mix" begin="64200" end="64800" period="exp(0.01111)" from="J5S_J5" to="J1_W" departLane="best" departSpeed="max"/>
    <flow id="s3_J5N_J5S" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="J5N_J5" to="J5_J5S" departLane="best" departSpeed="max"/>
    <flow id="s3_J5S_J5N" type="mix" begin="64200" end="64800" period="exp(0.01389)" from="J5S_J5" to="J5_J5N" departLane="best" departSpeed="max"/>
</routes>
