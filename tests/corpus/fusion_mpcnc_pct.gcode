%
(Fusion CAM)
( Posts processor: MPCNC.cps)
( Ranges Table:)
(   X: Min=-1.5 Max=41.5 Size=43)
(   Y: Min=-1.5 Max=31.5 Size=33)
(   Z: Min=-2 Max=5 Size=7)
( )
( Tools Table:)
(  T1 D=3 CR=0 - ZMIN=-2 - flat end mill )
( )
( *** START begin ***)
( --- Start custom gcode start.gcode)
% spindle enable
M62 P0
%( *** START end ***)
( )
( *** SECTION begin ***)
M3 S12000
G0 Z5 F300
X-1.5 Y0 F3000
G1 Z-1 F300
G1 Y30 F800
X40
Y0
X-1.5
Z-2 F300
G1 Y30 F800
X40
Y0
X-1.5
G0 Z5 F300
( *** SECTION end ***)
M5
M30
