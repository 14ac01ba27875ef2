<?xml version="1.0" encoding="UTF-8"?>
<!-- Signal programs written by tsc. Load with: sumo -a FILE -->
<additional>
    <!-- time-of-day schedule: 3 periods from [63000, 63600, 64200] s; programs tod0..tod2 -->
    <tlLogic id="J1" programID="tod2" type="static" offset="31">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="54" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="23" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="10" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod2" type="static" offset="31">
        <phase duration="78" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="10" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="27" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod2" type="static" offset="31">
        <phase duration="89" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="29" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod2" type="static" offset="31">
        <phase duration="96" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="22" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod2" type="static" offset="31">
        <phase duration="91" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="27" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J1" programID="tod1" type="static" offset="18">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="53" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="23" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="10" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod1" type="static" offset="18">
        <phase duration="80" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="10" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="24" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod1" type="static" offset="18">
        <phase duration="92" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="25" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod1" type="static" offset="18">
        <phase duration="94" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="23" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod1" type="static" offset="18">
        <phase duration="82" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="35" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J1" programID="tod0" type="static" offset="8">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="49" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="26" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="10" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod0" type="static" offset="8">
        <phase duration="76" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="10" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="27" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod0" type="static" offset="8">
        <phase duration="91" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="25" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod0" type="static" offset="8">
        <phase duration="90" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="26" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod0" type="static" offset="8">
        <phase duration="82" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="34" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <WAUT id="tod-J1" refTime="0" startProg="tod0">
        <wautSwitch time="63762" to="tod1"/>
        <wautSwitch time="64402" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J1" junctionID="J1"/>
    <WAUT id="tod-J2" refTime="0" startProg="tod0">
        <wautSwitch time="63762" to="tod1"/>
        <wautSwitch time="64402" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J2" junctionID="J2"/>
    <WAUT id="tod-J3" refTime="0" startProg="tod0">
        <wautSwitch time="63762" to="tod1"/>
        <wautSwitch time="64402" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J3" junctionID="J3"/>
    <WAUT id="tod-J4" refTime="0" startProg="tod0">
        <wautSwitch time="63762" to="tod1"/>
        <wautSwitch time="64402" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J4" junctionID="J4"/>
    <WAUT id="tod-J5" refTime="0" startProg="tod0">
        <wautSwitch time="63762" to="tod1"/>
        <wautSwitch time="64402" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J5" junctionID="J5"/>
</additional>
