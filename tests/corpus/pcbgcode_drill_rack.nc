(.../pcb-gcode-3.6.2.4/pcb-gcode.ulp)
(Copyright 2005 - 2012 by John Johnson)
(See readme.txt for licensing terms.)
(This file generated from the board:)
(.../minimill/corpus/rack_test.brd)
(Current profile is .../pcb-gcode-3.6.2.4/profiles/mach.pp  )
(This file generated 12/18/26 05:30 AM)
(Settings from pcb-machine.h)
(spindle on time = 0.0000)
(spindle speed = 18000.0000)
(tool change at 0.0000  0.0000  1.0000  )
(feed rate xy = F0     )
(feed rate z  = F12    )
(Z Axis Settings)
(  High     Up        Down     Drill)
(0.2000  	0.0400  	-0.0030 	-0.0650 )
(Settings from pcb-defaults.h)
(isolate min = 0.0050)
(isolate max = 0.0200)
(isolate step = 0.0050)
(Generated top drill, )
(Unit of measure: inch)
( Tool|       Size       |  Min Sub |  Max Sub |   Count )
( T01 | 0.700mm 0.0276in | 0.0000in | 0.0000in |       0 )
( T02 | 1.000mm 0.0394in | 0.0000in | 0.0000in |       0 )
( T03 | 3.200mm 0.1260in | 0.0000in | 0.0000in |       0 )
(Inch Mode)
G20
(Absolute Coordinates)
G90
S18000
G00 Z0.2000  
G00 X0.0000  Y0.0000  
M03
G04 P0.000000
M05
G00 Z1.0000  
G00 X0.0000  Y0.0000  
M06 T01  ; 0.0276  
G01 Z0.0000  F12    
M06 
G00 Z0.0400  
M03
G04 P0.000000
G82 X0.3000 Y0.3000  Z-0.0650 F12    R0.0400  P0.250000
G82 X0.4000 Y0.3000  
G82 X0.5000 Y0.3000  
M05
G00 Z1.0000  
G00 X0.0000  Y0.0000  
M06 T02  ; 0.0394  
G01 Z0.0000  F12    
M06 
G00 Z0.0400  
M03
G04 P0.000000
G82 X0.3000 Y0.8000  Z-0.0650 F12    R0.0400  P0.250000
G82 X0.8000 Y0.8000  
M05
G00 Z1.0000  
G00 X0.0000  Y0.0000  
M06 T03  ; 0.1260  
G01 Z0.0000  F12    
M06 
G00 Z0.0400  
M03
G04 P0.000000
G82 X1.2000 Y0.2000  Z-0.0650 F12    R0.0400  P0.250000
G82 X1.2000 Y1.0000  
G00 Z0.0400  
M05
G00 Z0.2000  
G00 X0.0000  Y0.0000  
M02
