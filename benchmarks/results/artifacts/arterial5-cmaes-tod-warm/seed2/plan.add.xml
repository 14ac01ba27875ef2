<?xml version="1.0" encoding="UTF-8"?>
<!-- Signal programs written by tsc. Load with: sumo -a FILE -->
<additional>
    <!-- time-of-day schedule: 3 periods from [63000, 63600, 64200] s; programs tod0..tod2 -->
    <tlLogic id="J1" programID="tod2" type="static" offset="64">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="46" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="21" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="13" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod2" type="static" offset="64">
        <phase duration="73" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="10" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="25" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod2" type="static" offset="64">
        <phase duration="83" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="28" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod2" type="static" offset="64">
        <phase duration="86" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="25" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod2" type="static" offset="64">
        <phase duration="81" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="30" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J1" programID="tod1" type="static" offset="29">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="45" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="24" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="12" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod1" type="static" offset="29">
        <phase duration="73" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="12" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="24" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod1" type="static" offset="29">
        <phase duration="87" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="25" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod1" type="static" offset="29">
        <phase duration="92" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="20" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod1" type="static" offset="29">
        <phase duration="88" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="24" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J1" programID="tod0" type="static" offset="8">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="50" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="22" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="10" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod0" type="static" offset="8">
        <phase duration="76" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="11" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="23" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod0" type="static" offset="8">
        <phase duration="82" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="31" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod0" type="static" offset="8">
        <phase duration="88" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="25" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod0" type="static" offset="8">
        <phase duration="82" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="31" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <WAUT id="tod-J1" refTime="0" startProg="tod0">
        <wautSwitch time="63620" to="tod1"/>
        <wautSwitch time="64358" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J1" junctionID="J1"/>
    <WAUT id="tod-J2" refTime="0" startProg="tod0">
        <wautSwitch time="63620" to="tod1"/>
        <wautSwitch time="64358" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J2" junctionID="J2"/>
    <WAUT id="tod-J3" refTime="0" startProg="tod0">
        <wautSwitch time="63620" to="tod1"/>
        <wautSwitch time="64358" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J3" junctionID="J3"/>
    <WAUT id="tod-J4" refTime="0" startProg="tod0">
        <wautSwitch time="63620" to="tod1"/>
        <wautSwitch time="64358" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J4" junctionID="J4"/>
    <WAUT id="tod-J5" refTime="0" startProg="tod0">
        <wautSwitch time="63620" to="tod1"/>
        <wautSwitch time="64358" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J5" junctionID="J5"/>
</additional>
