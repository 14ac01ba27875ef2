<?xml version="1.0" encoding="UTF-8"?>
<!-- Signal programs written by tsc. Load with: sumo -a FILE -->
<additional>
    <tlLogic id="32564122" programID="tsc" type="static" offset="4">
        <phase duration="51" state="GGGGGgrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrr"/>
        <phase duration="11" state="GrrrrrGGG"/> <!-- green 2 -->
        <phase duration="3" state="yrrrrryyy"/>
    </tlLogic>
    <tlLogic id="cluster_1757124350_1757124352" programID="tsc" type="static" offset="66">
        <phase duration="61" state="GGgrrGGG"/> <!-- green 1 -->
        <phase duration="3" state="yygrryyy"/>
        <phase duration="9" state="GGGrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrrr"/>
        <phase duration="7" state="rrrGGGrr"/> <!-- green 3 -->
        <phase duration="3" state="rrryyyrr"/>
    </tlLogic>
    <tlLogic id="cluster_306484187_cluster_1200363791_1200363826_1200363834_1200363898_1200363927_1200363938_1200363947_1200364074_1200364103_1507566554_1507566556_255882157_306484190" programID="tsc" type="static" offset="23">
        <phase duration="6" state="rrrrrrrrGGGG"/> <!-- green 1 -->
        <phase duration="3" state="rrrrrrrrGGyy"/>
        <phase duration="9" state="rrrrGGGGGGrr"/> <!-- green 2 -->
        <phase duration="3" state="rrrrGGyyyyrr"/>
        <phase duration="8" state="GGGGGGrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyrrrrrr"/>
    </tlLogic>
    <tlLogic id="gneJ143" programID="tsc" type="static" offset="4">
        <phase duration="41" state="rrrGGGGgGGGg"/> <!-- green 1 -->
        <phase duration="3" state="rrryyyygyyyg"/>
        <phase duration="5" state="rrrrrrrGrrrG"/> <!-- green 2 -->
        <phase duration="3" state="rrrrrrryrrry"/>
        <phase duration="22" state="GGGGrrrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="gneJ207" programID="tsc" type="static" offset="28">
        <phase duration="31" state="GGgGrGGG"/> <!-- green 1 -->
        <phase duration="3" state="yygyryyy"/>
        <phase duration="23" state="GGGrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyrrrrr"/>
        <phase duration="11" state="rrrGGGrr"/> <!-- green 3 -->
        <phase duration="3" state="rrryyyrr"/>
    </tlLogic>
    <tlLogic id="gneJ210" programID="tsc" type="static" offset="72">
        <phase duration="34" state="GGggrrrrrrGGGG"/> <!-- green 1 -->
        <phase duration="3" state="yyggrrrrrryyyy"/>
        <phase duration="10" state="GGGGrrrrrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="yyyyrrrrrrrrrr"/>
        <phase duration="41" state="rrrrGGGGGGGGrr"/> <!-- green 3 -->
        <phase duration="3" state="rrrryyyyyyyyrr"/>
    </tlLogic>
    <tlLogic id="gneJ260" programID="tsc" type="static" offset="68">
        <phase duration="29" state="GGGGGgrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyygrrr"/>
        <phase duration="6" state="rrrGGGrrr"/> <!-- green 2 -->
        <phase duration="3" state="rrryyyrrr"/>
        <phase duration="32" state="GrrrrrGGG"/> <!-- green 3 -->
        <phase duration="3" state="yrrrrryyy"/>
    </tlLogic>
</additional>
