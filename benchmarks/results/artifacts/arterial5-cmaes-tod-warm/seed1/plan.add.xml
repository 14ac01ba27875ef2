<?xml version="1.0" encoding="UTF-8"?>
<!-- Signal programs written by tsc. Load with: sumo -a FILE -->
<additional>
    <!-- time-of-day schedule: 3 periods from [63000, 63600, 64200] s; programs tod0..tod2 -->
    <tlLogic id="J1" programID="tod2" type="static" offset="72">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="41" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="13" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="10" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod2" type="static" offset="72">
        <phase duration="66" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="11" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="15" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod2" type="static" offset="72">
        <phase duration="71" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="24" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod2" type="static" offset="72">
        <phase duration="70" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="25" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod2" type="static" offset="72">
        <phase duration="66" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="29" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J1" programID="tod1" type="static" offset="42">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="52" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="27" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="12" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod1" type="static" offset="42">
        <phase duration="66" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="23" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="30" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod1" type="static" offset="42">
        <phase duration="86" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="36" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod1" type="static" offset="42">
        <phase duration="95" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="27" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod1" type="static" offset="42">
        <phase duration="96" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="26" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J1" programID="tod0" type="static" offset="84">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="36" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="19" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="10" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tod0" type="static" offset="84">
        <phase duration="60" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="10" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="23" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tod0" type="static" offset="84">
        <phase duration="72" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="24" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tod0" type="static" offset="84">
        <phase duration="72" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="24" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tod0" type="static" offset="84">
        <phase duration="72" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="24" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <WAUT id="tod-J1" refTime="0" startProg="tod0">
        <wautSwitch time="63749" to="tod1"/>
        <wautSwitch time="64414" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J1" junctionID="J1"/>
    <WAUT id="tod-J2" refTime="0" startProg="tod0">
        <wautSwitch time="63749" to="tod1"/>
        <wautSwitch time="64414" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J2" junctionID="J2"/>
    <WAUT id="tod-J3" refTime="0" startProg="tod0">
        <wautSwitch time="63749" to="tod1"/>
        <wautSwitch time="64414" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J3" junctionID="J3"/>
    <WAUT id="tod-J4" refTime="0" startProg="tod0">
        <wautSwitch time="63749" to="tod1"/>
        <wautSwitch time="64414" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J4" junctionID="J4"/>
    <WAUT id="tod-J5" refTime="0" startProg="tod0">
        <wautSwitch time="63749" to="tod1"/>
        <wautSwitch time="64414" to="tod2"/>
    </WAUT>
    <wautJunction wautID="tod-J5" junctionID="J5"/>
</additional>
