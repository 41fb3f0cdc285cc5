"""The arm's eye: ArUco markers around the sheet, a camera that photographs it between passes,
and the rectified, colour-corrected sheet compared with what the plan expected."""
