(* The one platform function the stand-in needs: TwinCAT's ADSLOGSTR, here the log
   sink of function_blocks.st_runtime.platform_log. *)
{attribute 'python' := 'function_blocks.st_runtime.platform_log:adslogstr'}
FUNCTION ADSLOGSTR : DINT
VAR_INPUT
    msgCtrlMask : DWORD;
    msgFmtStr : STRING(255);
    strArg : STRING(255);
END_VAR
END_FUNCTION

VAR_GLOBAL CONSTANT
    ADSLOG_MSGTYPE_HINT : DWORD := 1;
    ADSLOG_MSGTYPE_WARN : DWORD := 2;
    ADSLOG_MSGTYPE_ERROR : DWORD := 4;
END_VAR
