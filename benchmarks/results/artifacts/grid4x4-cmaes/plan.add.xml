<?xml version="1.0" encoding="UTF-8"?>
<!-- Signal programs written by tsc. Load with: sumo -a FILE -->
<additional>
    <tlLogic id="A0" programID="tsc" type="static" offset="0">
        <phase duration="8" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="11" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="7" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="11" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="12" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="12" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="6" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="7" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="A1" programID="tsc" type="static" offset="0">
        <phase duration="8" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="7" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="7" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="9" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="14" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="11" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="13" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="5" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="A2" programID="tsc" type="static" offset="0">
        <phase duration="11" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="15" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="7" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="11" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="8" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="8" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="8" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="6" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="A3" programID="tsc" type="static" offset="0">
        <phase duration="9" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="9" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="6" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="6" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="9" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="10" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="12" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="13" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="B0" programID="tsc" type="static" offset="0">
        <phase duration="10" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="8" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="6" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="10" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="15" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="6" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="9" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="10" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="B1" programID="tsc" type="static" offset="0">
        <phase duration="9" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="10" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="6" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="9" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="6" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="9" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="16" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="9" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="B2" programID="tsc" type="static" offset="0">
        <phase duration="13" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="11" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="7" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="12" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="16" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="5" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="B3" programID="tsc" type="static" offset="0">
        <phase duration="8" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="7" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="9" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="17" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="9" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="8" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="11" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="C0" programID="tsc" type="static" offset="0">
        <phase duration="14" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="10" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="8" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="8" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="10" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="11" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="6" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="7" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="C1" programID="tsc" type="static" offset="0">
        <phase duration="9" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="13" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="9" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="7" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="9" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="6" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="11" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="10" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="C2" programID="tsc" type="static" offset="0">
        <phase duration="8" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="8" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="7" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="11" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="7" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="8" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="8" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="17" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="C3" programID="tsc" type="static" offset="0">
        <phase duration="12" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="5" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="12" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="18" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="11" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="6" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="5" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="D0" programID="tsc" type="static" offset="0">
        <phase duration="7" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="7" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="14" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="8" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="8" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="11" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="9" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="10" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="D1" programID="tsc" type="static" offset="0">
        <phase duration="10" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="13" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="7" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="16" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="5" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="13" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="D2" programID="tsc" type="static" offset="0">
        <phase duration="22" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="5" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="10" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="5" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="9" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="13" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
    <tlLogic id="D3" programID="tsc" type="static" offset="0">
        <phase duration="6" state="GGGGGGrrrsssrrrrrrGGGGGGrrrsssrrrrrr"/> <!-- green 1 -->
        <phase duration="3" state="yyyyyyrrrsssrrrrrryyyyyyrrrsssrrrrrr"/>
        <phase duration="10" state="sssrrrGGGsssrrrrrrsssrrrGGGsssrrrrrr"/> <!-- green 2 -->
        <phase duration="3" state="sssrrrGGGsssrrrrrrsssrrryyysssrrrrrr"/>
        <phase duration="6" state="GGGGGGGGGsssrrrrrrsssrrrrrrsssrrrrrr"/> <!-- green 3 -->
        <phase duration="3" state="yyyyyyyyysssrrrrrrsssrrrrrrsssrrrrrr"/>
        <phase duration="5" state="sssrrrrrrsssrrrrrrGGGGGGGGGsssrrrrrr"/> <!-- green 4 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrryyyyyyyyysssrrrrrr"/>
        <phase duration="19" state="sssrrrrrrGGGGGGrrrsssrrrrrrGGGGGGrrr"/> <!-- green 5 -->
        <phase duration="3" state="sssrrrrrryyyyyyrrrsssrrrrrryyyyyyrrr"/>
        <phase duration="9" state="sssrrrrrrsssrrrGGGsssrrrrrrsssrrrGGG"/> <!-- green 6 -->
        <phase duration="3" state="sssrrrrrrsssrrryyysssrrrrrrsssrrrGGG"/>
        <phase duration="14" state="sssrrrrrrsssrrrrrrsssrrrrrrGGGGGGGGG"/> <!-- green 7 -->
        <phase duration="3" state="sssrrrrrrsssrrrrrrsssrrrrrryyyyyyyyy"/>
        <phase duration="5" state="sssrrrrrrGGGGGGGGGsssrrrrrrsssrrrrrr"/> <!-- green 8 -->
        <phase duration="3" state="sssrrrrrryyyyyyyyysssrrrrrrsssrrrrrr"/>
    </tlLogic>
</additional>
