(* Tc2_Utilities FB_FormatString, its T_Arg and E_ArgType, and the functions that make a
   T_Arg (Beckhoff Infosys, Tc2_Utilities: FB_FormatString, "Format specification",
   "Format error codes", T_Arg, F_BYTE ... F_STRING). The formatting is done by
   function_blocks/st_runtime/tc2_format.py. T_Arg.pData is a POINTER TO BYTE here
   (TwinCAT's PVOID is an address-sized integer), which is what ADR gives. *)
TYPE E_ArgType : (ARGTYPE_UNKNOWN := 0, ARGTYPE_BYTE, ARGTYPE_WORD, ARGTYPE_DWORD,
    ARGTYPE_REAL, ARGTYPE_LREAL, ARGTYPE_SINT, ARGTYPE_INT, ARGTYPE_DINT, ARGTYPE_USINT,
    ARGTYPE_UINT, ARGTYPE_UDINT, ARGTYPE_STRING, ARGTYPE_BOOL, ARGTYPE_BIGTYPE,
    ARGTYPE_ULARGE, ARGTYPE_UHUGE, ARGTYPE_LARGE, ARGTYPE_HUGE, ARGTYPE_LWORD,
    ARGTYPE_ULINT, ARGTYPE_LINT); END_TYPE

TYPE T_Arg :
STRUCT
    eType : E_ArgType := ARGTYPE_UNKNOWN;
    cbLen : UDINT := 0;
    pData : POINTER TO BYTE := 0;
END_STRUCT
END_TYPE

{attribute 'python' := 'function_blocks.st_runtime.tc2_format:format_text'}
FUNCTION PLATFORM_FORMAT_TEXT : T_MaxString
VAR_INPUT
    sFormat : T_MaxString;
    arg1, arg2, arg3, arg4, arg5, arg6, arg7, arg8, arg9, arg10 : T_Arg;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_format:format_error'}
FUNCTION PLATFORM_FORMAT_ERROR : UDINT
VAR_INPUT
    sFormat : T_MaxString;
    arg1, arg2, arg3, arg4, arg5, arg6, arg7, arg8, arg9, arg10 : T_Arg;
END_VAR
END_FUNCTION

(* Formats sFormat with arg1..arg10 when called: sOut, or bError and nErrId. *)
FUNCTION_BLOCK FB_FormatString
VAR_INPUT
    sFormat : T_MaxString;
    arg1, arg2, arg3, arg4, arg5, arg6, arg7, arg8, arg9, arg10 : T_Arg;
END_VAR
VAR_OUTPUT
    bError : BOOL;
    nErrId : UDINT;
    sOut : T_MaxString;
END_VAR
nErrId := PLATFORM_FORMAT_ERROR(sFormat, arg1, arg2, arg3, arg4, arg5, arg6, arg7, arg8,
                                arg9, arg10);
bError := nErrId <> 0;
IF bError THEN
    sOut := '';
ELSE
    sOut := PLATFORM_FORMAT_TEXT(sFormat, arg1, arg2, arg3, arg4, arg5, arg6, arg7, arg8,
                                 arg9, arg10);
END_IF
END_FUNCTION_BLOCK

FUNCTION F_BYTE : T_Arg
VAR_INPUT
    in : BYTE;
END_VAR
F_BYTE.eType := ARGTYPE_BYTE;
F_BYTE.cbLen := SIZEOF(in);
F_BYTE.pData := ADR(in);
END_FUNCTION

FUNCTION F_WORD : T_Arg
VAR_INPUT
    in : WORD;
END_VAR
F_WORD.eType := ARGTYPE_WORD;
F_WORD.cbLen := SIZEOF(in);
F_WORD.pData := ADR(in);
END_FUNCTION

FUNCTION F_DWORD : T_Arg
VAR_INPUT
    in : DWORD;
END_VAR
F_DWORD.eType := ARGTYPE_DWORD;
F_DWORD.cbLen := SIZEOF(in);
F_DWORD.pData := ADR(in);
END_FUNCTION

FUNCTION F_LWORD : T_Arg
VAR_INPUT
    in : LWORD;
END_VAR
F_LWORD.eType := ARGTYPE_LWORD;
F_LWORD.cbLen := SIZEOF(in);
F_LWORD.pData := ADR(in);
END_FUNCTION

FUNCTION F_SINT : T_Arg
VAR_INPUT
    in : SINT;
END_VAR
F_SINT.eType := ARGTYPE_SINT;
F_SINT.cbLen := SIZEOF(in);
F_SINT.pData := ADR(in);
END_FUNCTION

FUNCTION F_INT : T_Arg
VAR_INPUT
    in : INT;
END_VAR
F_INT.eType := ARGTYPE_INT;
F_INT.cbLen := SIZEOF(in);
F_INT.pData := ADR(in);
END_FUNCTION

FUNCTION F_DINT : T_Arg
VAR_INPUT
    in : DINT;
END_VAR
F_DINT.eType := ARGTYPE_DINT;
F_DINT.cbLen := SIZEOF(in);
F_DINT.pData := ADR(in);
END_FUNCTION

FUNCTION F_USINT : T_Arg
VAR_INPUT
    in : USINT;
END_VAR
F_USINT.eType := ARGTYPE_USINT;
F_USINT.cbLen := SIZEOF(in);
F_USINT.pData := ADR(in);
END_FUNCTION

FUNCTION F_UINT : T_Arg
VAR_INPUT
    in : UINT;
END_VAR
F_UINT.eType := ARGTYPE_UINT;
F_UINT.cbLen := SIZEOF(in);
F_UINT.pData := ADR(in);
END_FUNCTION

FUNCTION F_UDINT : T_Arg
VAR_INPUT
    in : UDINT;
END_VAR
F_UDINT.eType := ARGTYPE_UDINT;
F_UDINT.cbLen := SIZEOF(in);
F_UDINT.pData := ADR(in);
END_FUNCTION

FUNCTION F_ULINT : T_Arg
VAR_INPUT
    in : ULINT;
END_VAR
F_ULINT.eType := ARGTYPE_ULINT;
F_ULINT.cbLen := SIZEOF(in);
F_ULINT.pData := ADR(in);
END_FUNCTION

FUNCTION F_LINT : T_Arg
VAR_INPUT
    in : LINT;
END_VAR
F_LINT.eType := ARGTYPE_LINT;
F_LINT.cbLen := SIZEOF(in);
F_LINT.pData := ADR(in);
END_FUNCTION

FUNCTION F_REAL : T_Arg
VAR_INPUT
    in : REAL;
END_VAR
F_REAL.eType := ARGTYPE_REAL;
F_REAL.cbLen := SIZEOF(in);
F_REAL.pData := ADR(in);
END_FUNCTION

FUNCTION F_LREAL : T_Arg
VAR_INPUT
    in : LREAL;
END_VAR
F_LREAL.eType := ARGTYPE_LREAL;
F_LREAL.cbLen := SIZEOF(in);
F_LREAL.pData := ADR(in);
END_FUNCTION

FUNCTION F_BOOL : T_Arg
VAR_INPUT
    in : BOOL;
END_VAR
F_BOOL.eType := ARGTYPE_BOOL;
F_BOOL.cbLen := SIZEOF(in);
F_BOOL.pData := ADR(in);
END_FUNCTION

FUNCTION F_STRING : T_Arg
VAR_INPUT
    in : T_MaxString;
END_VAR
F_STRING.eType := ARGTYPE_STRING;
F_STRING.cbLen := SIZEOF(in);
F_STRING.pData := ADR(in);
END_FUNCTION
