<?xml version="1.0" encoding="UTF-8"?>
<!-- Signal programs written by tsc. Load with: sumo -a FILE -->
<additional>
    <tlLogic id="247379907" programID="tsc" type="static" offset="66">
        <phase duration="24" state="rrrrGGGggrrrrGGGgg"/> <!-- green 1 -->
        <phase duration="3" state="rrrryyyggrrrryyygg"/>
        <phase duration="6" state="rrrrrrrGGrrrrrrrGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryyrrrrrrryy"/>
        <phase duration="22" state="GGggrrrrrGGggrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyggrrrrryyggrrrrr"/>
        <phase duration="7" state="rrGGrrrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="rryyrrrrrrryyrrrrr"/>
    </tlLogic>
    <tlLogic id="252017285" programID="tsc" type="static" offset="16">
        <phase duration="6" state="rrrrGGggrrrrGGgg"/> <!-- green 1 -->
        <phase duration="3" state="rrrryyyyrrrryyyy"/>
        <phase duration="22" state="GGggrrrrGGggrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
    </tlLogic>
    <tlLogic id="256201389" programID="tsc" type="static" offset="12">
        <phase duration="22" state="rrrGGgGgg"/> <!-- green 1 -->
        <phase duration="3" state="rrryygygg"/>
        <phase duration="23" state="rrrrrGrGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrryryy"/>
        <phase duration="29" state="GGgGrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrrr"/>
    </tlLogic>
    <tlLogic id="26110729" programID="tsc" type="static" offset="59">
        <phase duration="23" state="rrrrGGGggrrrrGGGgg"/> <!-- green 1 -->
        <phase duration="3" state="rrrryyyggrrrryyygg"/>
        <phase duration="6" state="rrrrrrrGGrrrrrrrGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryyrrrrrrryy"/>
        <phase duration="43" state="GGggrrrrrGGggrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyggrrrrryyggrrrrr"/>
        <phase duration="6" state="rrGGrrrrrrrGGrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="rryyrrrrrrryyrrrrr"/>
    </tlLogic>
    <tlLogic id="280120513" programID="tsc" type="static" offset="104">
        <phase duration="56" state="GggrrrGGg"/> <!-- green 1 -->
        <phase duration="3" state="yggrrryyg"/>
        <phase duration="7" state="rGGrrrrrG"/> <!-- green 2 -->
        <phase duration="3" state="ryyrrrrry"/>
        <phase duration="40" state="rrrGGgGrr"/> <!-- green 3 -->
        <phase duration="3" state="rrryyyyrr"/>
    </tlLogic>
    <tlLogic id="32319828" programID="tsc" type="static" offset="78">
        <phase duration="98" state="GGggGGgg"/> <!-- green 1 -->
        <phase duration="3" state="yyggyygg"/>
        <phase duration="6" state="rrGGrrGG"/> <!-- green 2 -->
        <phase duration="3" state="rryyrryy"/>
    </tlLogic>
    <tlLogic id="62426694" programID="tsc" type="static" offset="0">
        <phase duration="32" state="GGgGggrrr"/> <!-- green 1 -->
        <phase duration="3" state="yygyggrrr"/>
        <phase duration="9" state="rrGrGGrrr"/> <!-- green 2 -->
        <phase duration="3" state="rryryyrrr"/>
        <phase duration="25" state="GrrrrrGGg"/> <!-- green 3 -->
        <phase duration="3" state="yrrrrryyy"/>
    </tlLogic>
    <tlLogic id="cluster_1098574052_1098574061_247379905" programID="tsc" type="static" offset="20">
        <phase duration="55" state="rrrrGGggrrrrGGgg"/> <!-- green 1 -->
        <phase duration="3" state="rrrryyggrrrryygg"/>
        <phase duration="6" state="rrrrrrGGrrrrrrGG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrryyrrrrrryy"/>
        <phase duration="18" state="GGggrrrrGGggrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyggrrrryyggrrrr"/>
        <phase duration="6" state="rrGGrrrrrrGGrrrr"/> <!-- green 4 -->
        <phase duration="3" state="rryyrrrrrryyrrrr"/>
    </tlLogic>
</additional>
