(* Tc2_System ST_LibVersion (Beckhoff Infosys, Tc2_System, "Data types"): a library's
   version. *)
TYPE ST_LibVersion :
STRUCT
    iMajor : WORD; iMinor : WORD; iBuild : WORD; iRevision : WORD; nFlags : DWORD;
    sVersion : STRING(23);
END_STRUCT
END_TYPE
