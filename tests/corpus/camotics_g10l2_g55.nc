(Bracket bottom)
G90 G21

T1 M6 (Reset tool)
(Reset coordinate systems)
G10 L2 P1 X0.0000 Y0.0000 Z0.0000
G10 L2 P2 X0.0000 Y0.0000 Z0.0000
G55 (Select Coordinate System 2)
G49 (Reset tool length compensation)
G10 L2 P2 X0.0000 Y0.0000 Z0.0000
G55 (Select Coordinate System 2)

(Pockets)
(Tool: 1/8 in Carbide End Mill)
T1 M6

(Pocket: Layer 2)
G00 Z2 S12000M03
X-2.5 Y-2.5
Z0
G01 Z-1 F500
G03X2.5 Y-2.5 I2.5 J2.5
X2.5 Y2.5 I0 J2.5
X-2.5 Y2.5 I-2.5 J0
X-2.5 Y-2.5 I0 J-2.5
G01 X-6 Y-6
X6 Y-6
X6 Y6
X-6 Y6
X-6 Y-6
G00 Z2

(Profile: Layer 1)
Z2 S12000M03
X-21.6 Y-15.6
Z0
G01 Z-1.5 F500
X21.6 Y-15.6
G03X23.6 Y-13.6 I0 J2
G01 X23.6 Y13.6
G03X21.6 Y15.6 I-2 J0
G01 X-21.6 Y15.6
G03X-23.6 Y13.6 I0 J-2
G01 X-23.6 Y-13.6
G03X-21.6 Y-15.6 I2 J0
G00 Z2
M02
