"""The paper's printed values, transcribed as printed (strings keep the printed digits).

Source: Lim, "Submatrix Approach to Stiffness Matrix Correction Using Modal Test
Data", AIAA Journal, Tables 1-11, with the OCR glitches corrected (Table 1's
exact (1,2) and corrected (3,5) are negative; Table 10's (2,2) is 113.6 and
-35.5 is (2,3); Table 11's decimal commas are points).
"""

from __future__ import annotations

#: The 16 nonzero upper-triangular coefficients of Tables 1, 7 and 10 (1-based).
COEFFICIENTS = (
    (1, 1), (1, 2), (2, 2), (2, 3), (3, 3), (3, 5), (4, 4), (4, 5),
    (4, 6), (5, 5), (6, 6), (6, 7), (6, 8), (7, 7), (7, 8), (8, 8),
)  # fmt: skip

#: Table 1: stiffness coefficients with exact normal modes (Problem 1).
TABLE_1 = {
    "analytical": "2.0 -2.0 1512.0 -10.0 1710.0 -200.0 850.0 -200.0 -200.0 850.0 1714.0 -10.0 -4.0 1512.0 -2.0 6.0",
    "corrected": "1.5 -1.5 1011.5 -10.0 1110.0 -100.0 1100.0 -100.0 -100.0 1100.0 1112.0 -10.0 -2.0 1011.5 -1.5 3.5",
    "exact": "1.5 -1.5 1011.5 -10.0 1110.0 -100.0 1100.0 -100.0 -100.0 1100.0 1112.0 -10.0 -2.0 1011.5 -1.5 3.5",
}

#: Table 2: spring constants k1..k6 with exact normal modes.
TABLE_2 = {
    "analytical": "1500.0 10.0 450.0 200.0 2.0 4.0",
    "corrected": "1000.0 10.0 900.0 100.0 1.5 2.0",
    "exact": "1000.0 10.0 900.0 100.0 1.5 2.0",
}

#: Table 6, present-method column: scaling factors s1..s6 with 1, 2 or 3 exact modes.
TABLE_6 = {"present": "-500.0 0.0 450.0 -100.0 -0.5 -2.0"}

#: Table 7, present-method columns: coefficients with Kabe's simulated / orthogonalized modes.
TABLE_7 = {
    "analytical": "2.0 -2.0 1512.0 -10.0 1710.0 -200.0 850.0 -200.0 -200.0 850.0 1714.0 -10.0 -4.0 1512.0 -2.0 6.0",
    "sim 1": "3.5 -3.5 957.9 -0.4 977.1 -22.7 976.9 -22.7 -22.7 976.9 974.7 -0.4 2.5 957.9 -3.5 1.0",
    "sim 2": "1.7 -1.7 1011.1 -9.3 1113.6 -104.2 1108.2 -104.2 -104.2 1108.2 1115.9 -9.3 -2.2 1011.1 -1.7 3.9",
    "orth 1": "1.6 -1.6 955.0 -1.0 972.1 -18.6 970.1 -18.6 -18.6 970.1 973.5 -1.0 -1.4 955.0 -1.6 3.0",
    "orth 2": "1.5 -1.5 1011.7 -10.4 1109.8 -99.7 1099.5 -99.7 -99.7 1099.5 1112.8 -10.4 -3.0 1011.7 -1.5 4.5",
    "exact": "1.5 -1.5 1011.5 -10.0 1110.0 -100.0 1100.0 -100.0 -100.0 1100.0 1112.0 -10.0 -2.0 1011.5 -1.5 3.5",
}

#: Table 8: spring constants k1..k6.
TABLE_8 = {
    "sim 1": "954.0 0.4 931.5 22.7 3.5 -2.5",
    "sim 2": "1000.1 9.3 899.8 104.2 1.7 2.2",
    "orth 1": "952.4 1.0 932.8 18.6 1.6 1.4",
    "orth 2": "999.7 10.4 900.2 99.7 1.5 3.0",
}

#: Table 9: scaling factors s1..s6.
TABLE_9 = {
    "sim 1": "-546.0 -9.6 481.5 -177.3 1.5 -6.5",
    "sim 2": "-499.9 -0.7 449.8 -95.8 -0.3 -1.77",
    "orth 1": "-547.6 -9.0 482.8 -181.4 -0.4 -2.6",
    "orth 2": "-500.3 0.4 450.2 -100.3 -0.5 -1.0",
}

#: Table 10: finite-element coefficients corrected through the Guyan TAM (Problem 2).
TABLE_10 = {
    "analytical": "45 -45 135 -50 110 -20 80 -20 -20 80 125 -50 -15 135 -45 60",
    "modes 1,2": "28.3 -28.3 113.6 -35.5 105.5 -20.2 99.0 -20.2 -20.2 99.0 116.8 -35.5 -11.3 113.6 -28.3 39.5",
    "modes 2,3": "27.8 -27.8 114.3 -37.1 107.1 -20.5 100.3 -20.5 -20.5 100.3 118.3 -37.1 -11.2 114.3 -27.8 39.0",
    "modes 1,2,3": "28.4 -28.4 114.9 -36.9 107.0 -20.5 100.3 -20.5 -20.5 100.3 118.0 -36.9 -11.0 114.9 -28.4 39.5",
    "exact": "30 -30 120 -40 110 -20 100 -20 -20 100 120 -40 -10 120 -30 40",
}

#: Table 11: natural frequencies in rad/s (Problem 2).
TABLE_11 = {
    "exact, full": "6.130 8.288 9.688 10.678 12.831 25.174 44.815 47.108",
    "exact, Guyan": "6.130 8.312 9.693 10.678 12.831",
    "corrupted, full": "5.827 7.571 8.770 11.856 14.148 30.782 40.132 47.202",
    "corrupted, Guyan": "5.829 7.593 8.781 11.860 14.150",
    "TAM, modes 1,2": "6.129 8.288 9.628 10.682 12.414",
    "TAM, modes 2,3": "6.111 8.288 9.688 10.654 12.490",
    "TAM, modes 1,2,3": "6.119 8.291 9.688 10.674 12.516",
    "FE, modes 1,2": "6.123 8.192 9.601 10.679 12.411 24.437 44.595 46.124",
    "FE, modes 2,3": "6.108 8.201 9.662 10.651 12.487 24.219 44.879 46.464",
    "FE, modes 1,2,3": "6.115 8.204 9.662 10.671 12.513 24.505 44.883 46.445",
}
