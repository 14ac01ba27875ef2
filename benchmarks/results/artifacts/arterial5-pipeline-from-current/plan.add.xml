<?xml version="1.0" encoding="UTF-8"?>
<!-- Signal programs written by tsc. Load with: sumo -a FILE -->
<additional>
    <tlLogic id="J1" programID="tsc" type="static" offset="20">
        <phase duration="10" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="10" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="59" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="23" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="10" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tsc" type="static" offset="44">
        <phase duration="74" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="20" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="26" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tsc" type="static" offset="32">
        <phase duration="98" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="25" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tsc" type="static" offset="87">
        <phase duration="97" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="26" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tsc" type="static" offset="104">
        <phase duration="90" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="33" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
</additional>
