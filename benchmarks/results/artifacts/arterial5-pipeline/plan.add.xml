<?xml version="1.0" encoding="UTF-8"?>
<!-- Signal programs written by tsc. Load with: sumo -a FILE -->
<additional>
    <tlLogic id="J1" programID="tsc" type="static" offset="41">
        <phase duration="4" state="rrrrrrGrrrrrrG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="6" state="rrrrrrrrrrGGGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="31" state="rrrGGGrrrrGGGr"/> <!-- green 3 -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="18" state="GGrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="7" state="rrGrrrrrrGrrrr"/> <!-- green 5 -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" programID="tsc" type="static" offset="75">
        <phase duration="50" state="rrrrGGGgrrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="5" state="rrrrrrrGrrrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="19" state="GGGgrrrrGGGgrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" programID="tsc" type="static" offset="78">
        <phase duration="55" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="22" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" programID="tsc" type="static" offset="30">
        <phase duration="55" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="22" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" programID="tsc" type="static" offset="32">
        <phase duration="54" state="rrrGGGgrrrGGGg"/> <!-- green 1 -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="23" state="GGgrrrrGGgrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
</additional>
