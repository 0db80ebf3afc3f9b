(* ADSLOGSTR, ADSLOGDINT and the ADSLOG_MSGTYPE_* control mask bits (Beckhoff Infosys, Tc2_System,
   ADSLOGSTR and ADSLOGDINT). The message goes to the run's log
   (function_blocks/st_runtime/platform_log.py). *)
VAR_GLOBAL CONSTANT
    ADSLOG_MSGTYPE_HINT : DWORD := 16#01;
    ADSLOG_MSGTYPE_WARN : DWORD := 16#02;
    ADSLOG_MSGTYPE_ERROR : DWORD := 16#04;
    ADSLOG_MSGTYPE_LOG : DWORD := 16#10;
    ADSLOG_MSGTYPE_MSGBOX : DWORD := 16#20;
    ADSLOG_MSGTYPE_RESOURCE : DWORD := 16#40;
    ADSLOG_MSGTYPE_STRING : DWORD := 16#80;
END_VAR

{attribute 'python' := 'function_blocks.st_runtime.tc2_system:adslogstr'}
FUNCTION ADSLOGSTR : DINT
VAR_INPUT
    msgCtrlMask : DWORD;
    msgFmtStr : T_MaxString;
    strArg : T_MaxString;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_system:adslogdint'}
FUNCTION ADSLOGDINT : DINT
VAR_INPUT
    msgCtrlMask : DWORD;
    msgFmtStr : T_MaxString;
    dintArg : DINT;
END_VAR
END_FUNCTION
