%YAML:1.0
---
# skelcap easymocap-intri v1, written by skelcap, see docs/FORMATS.md
names:
   - cam00
   - cam01
   - cam02
   - cam03
   - cam04
   - cam05
K_cam00: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.2600481109738382e+02, 0., 3.8950000000000000e+02, 0.,
       5.2600481109738382e+02, 2.8950000000000000e+02, 0., 0., 1. ]
dist_cam00: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
dist_model_cam00: none
H_cam00: 580
W_cam00: 780
K_cam01: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.2588759004088718e+02, 0., 3.8950000000000000e+02, 0.,
       5.2588759004088718e+02, 2.8950000000000000e+02, 0., 0., 1. ]
dist_cam01: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
dist_model_cam01: none
H_cam01: 580
W_cam01: 780
K_cam02: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.3198732221237401e+02, 0., 3.8950000000000000e+02, 0.,
       5.3198732221237401e+02, 2.8950000000000000e+02, 0., 0., 1. ]
dist_cam02: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
dist_model_cam02: none
H_cam02: 580
W_cam02: 780
K_cam03: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 4.5817279959379408e+02, 0., 3.8950000000000000e+02, 0.,
       4.5817279959379408e+02, 2.8950000000000000e+02, 0., 0., 1. ]
dist_cam03: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
dist_model_cam03: none
H_cam03: 580
W_cam03: 780
K_cam04: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.2251806600608438e+02, 0., 3.8950000000000000e+02, 0.,
       5.2251806600608438e+02, 2.8950000000000000e+02, 0., 0., 1. ]
dist_cam04: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
dist_model_cam04: none
H_cam04: 580
W_cam04: 780
K_cam05: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 5.5529430222475366e+02, 0., 3.8950000000000000e+02, 0.,
       5.5529430222475366e+02, 2.8950000000000000e+02, 0., 0., 1. ]
dist_cam05: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
dist_model_cam05: none
H_cam05: 580
W_cam05: 780
