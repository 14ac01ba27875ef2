<?xml version="1.0" encoding="UTF-8"?>
<!-- arterial5 traffic-light programs: the "current" fixed-time plan (programID "current").
     One common 150-s cycle, offset 0 everywhere; the splits date from an older count
     (side streets get more green than today's demand needs, and 150 s is long for it).
     Each green phase is followed by its yellow (3-4 s) and, where no movement carries on,
     a 2-s all-red. Link indices follow netconvert's order: approaches from N, E, S, W;
     per approach right, through, left. -->
<tlLogics>
    <tlLogic id="J1" type="static" programID="current" offset="0">
        <!-- cycle 150 s. link index: approach (from)/turn
             0=Nr 1=Ns 2=Nl 3=Er 4=Es 5=Es 6=El 7=Sr 8=Ss 9=Sl 10=Wr 11=Ws 12=Ws 13=Wl (s=through l=left r=right) -->
        <phase duration="12" state="rrrrrrGrrrrrrG"/>  <!-- green 1: arterial protected left, both directions (leading) -->
        <phase duration="3" state="rrrrrryrrrrrrG"/>
        <phase duration="14" state="rrrrrrrrrrGGGG"/>  <!-- green 2: eastbound advance: EB left + EB through/right -->
        <phase duration="3" state="rrrrrrrrrrGGGy"/>
        <phase duration="56" state="rrrGGGrrrrGGGr"/>  <!-- green 3: arterial through (+right), both directions -->
        <phase duration="4" state="rrryyyrrrryyyr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="32" state="GGrrrrrGGrrrrr"/>  <!-- green 4: side street through (+right) -->
        <phase duration="3" state="yyrrrrryyrrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="14" state="rrGrrrrrrGrrrr"/>  <!-- green 5: side street protected left, both -->
        <phase duration="3" state="rryrrrrrryrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J2" type="static" programID="current" offset="0">
        <!-- cycle 150 s. link index: approach (from)/turn
             0=Nr 1=Ns 2=Ns 3=Nl 4=Er 5=Es 6=Es 7=El 8=Sr 9=Ss 10=Ss 11=Sl 12=Wr 13=Ws 14=Ws 15=Wl (s=through l=left r=right) -->
        <phase duration="66" state="rrrrGGGgrrrrGGGg"/>  <!-- green 1: arterial through (+right), permissive left -->
        <phase duration="4" state="rrrryyygrrrryyyg"/>
        <phase duration="18" state="rrrrrrrGrrrrrrrG"/>  <!-- green 2: arterial protected left (lagging, both) -->
        <phase duration="3" state="rrrrrrryrrrrrrry"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
        <phase duration="52" state="GGGgrrrrGGGgrrrr"/>  <!-- green 3: side street, all movements, permissive left -->
        <phase duration="3" state="yyyyrrrryyyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J3" type="static" programID="current" offset="0">
        <!-- cycle 150 s. link index: approach (from)/turn
             0=Nr 1=Ns 2=Nl 3=Er 4=Es 5=Es 6=El 7=Sr 8=Ss 9=Sl 10=Wr 11=Ws 12=Ws 13=Wl (s=through l=left r=right) -->
        <phase duration="80" state="rrrGGGgrrrGGGg"/>  <!-- green 1: arterial, permissive left -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="59" state="GGgrrrrGGgrrrr"/>  <!-- green 2: side street, permissive left -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J4" type="static" programID="current" offset="0">
        <!-- cycle 150 s. link index: approach (from)/turn
             0=Nr 1=Ns 2=Nl 3=Er 4=Es 5=Es 6=El 7=Sr 8=Ss 9=Sl 10=Wr 11=Ws 12=Ws 13=Wl (s=through l=left r=right) -->
        <phase duration="80" state="rrrGGGgrrrGGGg"/>  <!-- green 1: arterial, permissive left -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="59" state="GGgrrrrGGgrrrr"/>  <!-- green 2: side street, permissive left -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
    <tlLogic id="J5" type="static" programID="current" offset="0">
        <!-- cycle 150 s. link index: approach (from)/turn
             0=Nr 1=Ns 2=Nl 3=Er 4=Es 5=Es 6=El 7=Sr 8=Ss 9=Sl 10=Wr 11=Ws 12=Ws 13=Wl (s=through l=left r=right) -->
        <phase duration="80" state="rrrGGGgrrrGGGg"/>  <!-- green 1: arterial, permissive left -->
        <phase duration="4" state="rrryyyyrrryyyy"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
        <phase duration="59" state="GGgrrrrGGgrrrr"/>  <!-- green 2: side street, permissive left -->
        <phase duration="3" state="yyyrrrryyyrrrr"/>
        <phase duration="2" state="rrrrrrrrrrrrrr"/>
    </tlLogic>
</tlLogics>
