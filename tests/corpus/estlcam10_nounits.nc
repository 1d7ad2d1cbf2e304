%
(Project bracket)
(Created by Estlcam version 10 build 10.112)
(Machining time about 00:00:41 hours)

(Required tools:)
(End mill 1/8 inch)

G90
M03 S18000


(No. 1: Engraving 1)
G00 Z0.2000
G00 X0.2500 Y0.2500
G00 Z0.0200
G01 Z-0.0200 F10
G01 X1.7500 F40
G01 Y1.0000
G01 X0.2500
G01 Y0.2500
G01 Z-0.0400 F10
G01 X1.7500 F40
G01 Y1.0000
G01 X0.2500
G01 Y0.2500
G00 Z0.2000
G00 X0.0000 Y0.0000

M05
M30
%
