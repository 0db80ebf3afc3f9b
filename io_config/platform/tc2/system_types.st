(* Tc2_System types and constants (Beckhoff Infosys, Tc2_System, "Data types" and
   "Global constants"). Part of the capsule-plc ST platform library. *)
TYPE T_MaxString : STRING(255); END_TYPE
TYPE T_AmsNetId : STRING(23); END_TYPE
TYPE ST_LibVersion :
STRUCT
    iMajor : WORD; iMinor : WORD; iBuild : WORD; iRevision : WORD; nFlags : DWORD;
    sVersion : STRING(23);
END_STRUCT
END_TYPE
VAR_GLOBAL CONSTANT
    MAX_STRING_LENGTH : UDINT := 255;
END_VAR
