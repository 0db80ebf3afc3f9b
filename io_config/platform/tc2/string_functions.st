(* Tc2_Utilities string functions (Beckhoff Infosys, Tc2_Utilities: F_LTrim, F_RTrim,
   F_ToLCase, F_ToUCase). *)
FUNCTION F_LTrim : T_MaxString
VAR_INPUT
    in : T_MaxString;
END_VAR
VAR
    first : INT := 1;
END_VAR
WHILE first <= LEN(in) AND MID(in, 1, first) = ' ' DO
    first := first + 1;
END_WHILE
F_LTrim := RIGHT(in, LEN(in) - first + 1);
END_FUNCTION

FUNCTION F_RTrim : T_MaxString
VAR_INPUT
    in : T_MaxString;
END_VAR
VAR
    last : INT;
END_VAR
last := LEN(in);
WHILE last >= 1 AND MID(in, 1, last) = ' ' DO
    last := last - 1;
END_WHILE
F_RTrim := LEFT(in, last);
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_utilities:to_lower'}
FUNCTION F_ToLCase : T_MaxString
VAR_INPUT
    in : T_MaxString;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_utilities:to_upper'}
FUNCTION F_ToUCase : T_MaxString
VAR_INPUT
    in : T_MaxString;
END_VAR
END_FUNCTION
