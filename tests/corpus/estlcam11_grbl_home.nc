(Project bracket)
(Created by Estlcam version 11 build 11.245)
(Machining time about 00:00:21 hours)

(Required tools:)
(End mill 3mm)
$H
G21
G90
G94
M03 S24000
G00 Z5.0000


(No. 1: Slot 1)
G00 X4.0000 Y6.0000
G00 Z0.5000
G01 Z0.0000 F300 S24000
G01 Z-0.5000
G01 X26.0000 F900
G01 Z-1.0000 F300
G01 X4.0000 F900
G00 Z5.0000

M05
M30
