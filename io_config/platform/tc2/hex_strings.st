(* Tc2_Utilities BYTE_TO_HEXSTR, WORD_TO_HEXSTR, DWORD_TO_HEXSTR, LWORD_TO_HEXSTR
   (Beckhoff Infosys, Tc2_Utilities): a number in base 16, at least iPrecision
   digits. *)
{attribute 'python' := 'function_blocks.st_runtime.tc2_utilities:hex_string'}
FUNCTION BYTE_TO_HEXSTR : T_MaxString
VAR_INPUT
    in : BYTE;
    iPrecision : INT;
    bLoCase : BOOL := FALSE;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_utilities:hex_string'}
FUNCTION WORD_TO_HEXSTR : T_MaxString
VAR_INPUT
    in : WORD;
    iPrecision : INT;
    bLoCase : BOOL := FALSE;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_utilities:hex_string'}
FUNCTION DWORD_TO_HEXSTR : T_MaxString
VAR_INPUT
    in : DWORD;
    iPrecision : INT;
    bLoCase : BOOL := FALSE;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_utilities:hex_string'}
FUNCTION LWORD_TO_HEXSTR : T_MaxString
VAR_INPUT
    in : LWORD;
    iPrecision : INT;
    bLoCase : BOOL := FALSE;
END_VAR
END_FUNCTION
