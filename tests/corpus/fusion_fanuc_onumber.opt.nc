%
(minimill optimize --method physics: feeds rewritten from fusion_fanuc_onumber.nc; only F words changed or added)
(limits: chip_load_mm=0.076, force_n=814.301, power_w=333.333, contour_error_um=50; feeds 10..15000 mm/min)
O1001 (BRACKET)
(T1 D=6. CR=0. - ZMIN=-1.5 - FLAT END MILL)
N10 G90 G94 G17 G49 G40 G80
N15 G21
N20 G28 G91 Z0.
N25 G90

(2D CONTOUR1)
N30 T1 M6
N35 S10000 M3
N40 G54
N45 M8
N50 G0 X-4. Y5.
N55 G43 Z15. H1
N60 G0 Z5.
N65 G1 Z-1.5 F300.
N70 X45. F1000.
N75 G3 X50. Y10. I0. J5.
N80 G1 Y30.
N85 G3 X45. Y35. I-5. J0.
N90 G1 X5.
N95 G3 X0. Y30. I0. J-5.
N100 G1 Y10.
N105 G3 X5. Y5. I5. J0. F1151.1
N110 G0 Z15.
N115 M9
N120 G28 G91 Z0.
N125 G90
N130 G28 G91 X0. Y0.
N135 G90
N140 M5
N145 M30
%
