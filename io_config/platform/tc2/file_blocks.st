(* Tc2_System file blocks (Beckhoff Infosys, Tc2_System: FB_FileOpen, FB_FileClose,
   FB_FileWrite, FB_FileRead, FB_FilePuts, FB_FileDelete) over the local file system, only under the
   allowed folder (function_blocks/st_runtime/tc2_files.py). Each block does its work
   in the cycle of the rising edge of bExecute: bBusy is never TRUE; bError and nErrID
   (an ADS return code) hold until the next rising edge. sNetId, ePath and tTimeout are
   accepted and not used. *)
VAR_GLOBAL CONSTANT
    FOPEN_MODEREAD : DWORD := 16#0001;
    FOPEN_MODEWRITE : DWORD := 16#0002;
    FOPEN_MODEAPPEND : DWORD := 16#0004;
    FOPEN_MODEPLUS : DWORD := 16#0008;
    FOPEN_MODEBINARY : DWORD := 16#0010;
    FOPEN_MODETEXT : DWORD := 16#0020;
    DEFAULT_ADS_TIMEOUT : TIME := T#5S;
END_VAR

TYPE E_OpenPath : (PATH_GENERIC := 1, PATH_BOOTPRJ := 2, PATH_BOOTDATA := 3,
    PATH_BOOTPATH := 4); END_TYPE

{attribute 'python' := 'function_blocks.st_runtime.tc2_files:open_file'}
FUNCTION PLATFORM_FILE_OPEN : DINT
VAR_INPUT
    sPathName : T_MaxString;
    nMode : DWORD;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_files:close_file'}
FUNCTION PLATFORM_FILE_CLOSE : UDINT
VAR_INPUT
    hFile : UINT;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_files:write_file'}
FUNCTION PLATFORM_FILE_WRITE : DINT
VAR_INPUT
    hFile : UINT;
    pWriteBuff : POINTER TO BYTE;
    cbWriteLen : UDINT;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_files:read_file'}
FUNCTION PLATFORM_FILE_READ : DINT
VAR_INPUT
    hFile : UINT;
    pReadBuff : POINTER TO BYTE;
    cbReadLen : UDINT;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_files:puts_file'}
FUNCTION PLATFORM_FILE_PUTS : UDINT
VAR_INPUT
    hFile : UINT;
    sLine : T_MaxString;
END_VAR
END_FUNCTION

{attribute 'python' := 'function_blocks.st_runtime.tc2_files:delete_file'}
FUNCTION PLATFORM_FILE_DELETE : UDINT
VAR_INPUT
    sPathName : T_MaxString;
END_VAR
END_FUNCTION

FUNCTION_BLOCK FB_FileOpen
VAR_INPUT
    sNetId : T_AmsNetId;
    sPathName : T_MaxString;
    nMode : DWORD;
    ePath : E_OpenPath := PATH_GENERIC;
    bExecute : BOOL;
    tTimeout : TIME := DEFAULT_ADS_TIMEOUT;
END_VAR
VAR_OUTPUT
    bBusy : BOOL;
    bError : BOOL;
    nErrId : UDINT;
    hFile : UINT;
END_VAR
VAR
    bLastExecute : BOOL;
    nResult : DINT;
END_VAR
IF bExecute AND NOT bLastExecute THEN
    nResult := PLATFORM_FILE_OPEN(sPathName, nMode);
    bError := nResult < 0;
    IF bError THEN
        nErrId := DINT_TO_UDINT(-nResult);
        hFile := 0;
    ELSE
        nErrId := 0;
        hFile := DINT_TO_UINT(nResult);
    END_IF
END_IF
bLastExecute := bExecute;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_FileClose
VAR_INPUT
    sNetId : T_AmsNetId;
    hFile : UINT;
    bExecute : BOOL;
    tTimeout : TIME := DEFAULT_ADS_TIMEOUT;
END_VAR
VAR_OUTPUT
    bBusy : BOOL;
    bError : BOOL;
    nErrId : UDINT;
END_VAR
VAR
    bLastExecute : BOOL;
END_VAR
IF bExecute AND NOT bLastExecute THEN
    nErrId := PLATFORM_FILE_CLOSE(hFile);
    bError := nErrId <> 0;
END_IF
bLastExecute := bExecute;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_FileWrite
VAR_INPUT
    sNetId : T_AmsNetId;
    hFile : UINT;
    pWriteBuff : POINTER TO BYTE;
    cbWriteLen : UDINT;
    bExecute : BOOL;
    tTimeout : TIME := DEFAULT_ADS_TIMEOUT;
END_VAR
VAR_OUTPUT
    bBusy : BOOL;
    bError : BOOL;
    nErrId : UDINT;
    cbWrite : UDINT;
END_VAR
VAR
    bLastExecute : BOOL;
    nResult : DINT;
END_VAR
IF bExecute AND NOT bLastExecute THEN
    nResult := PLATFORM_FILE_WRITE(hFile, pWriteBuff, cbWriteLen);
    bError := nResult < 0;
    IF bError THEN
        nErrId := DINT_TO_UDINT(-nResult);
        cbWrite := 0;
    ELSE
        nErrId := 0;
        cbWrite := DINT_TO_UDINT(nResult);
    END_IF
END_IF
bLastExecute := bExecute;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_FileRead
VAR_INPUT
    sNetId : T_AmsNetId;
    hFile : UINT;
    pReadBuff : POINTER TO BYTE;
    cbReadLen : UDINT;
    bExecute : BOOL;
    tTimeout : TIME := DEFAULT_ADS_TIMEOUT;
END_VAR
VAR_OUTPUT
    bBusy : BOOL;
    bError : BOOL;
    nErrId : UDINT;
    cbRead : UDINT;
    bEOF : BOOL;
END_VAR
VAR
    bLastExecute : BOOL;
    nResult : DINT;
END_VAR
IF bExecute AND NOT bLastExecute THEN
    nResult := PLATFORM_FILE_READ(hFile, pReadBuff, cbReadLen);
    bError := nResult < 0;
    IF bError THEN
        nErrId := DINT_TO_UDINT(-nResult);
        cbRead := 0;
        bEOF := FALSE;
    ELSE
        nErrId := 0;
        cbRead := DINT_TO_UDINT(nResult);
        bEOF := cbRead < cbReadLen;
    END_IF
END_IF
bLastExecute := bExecute;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_FilePuts
VAR_INPUT
    sNetId : T_AmsNetId;
    hFile : UINT;
    sLine : T_MaxString;
    bExecute : BOOL;
    tTimeout : TIME := DEFAULT_ADS_TIMEOUT;
END_VAR
VAR_OUTPUT
    bBusy : BOOL;
    bError : BOOL;
    nErrId : UDINT;
END_VAR
VAR
    bLastExecute : BOOL;
END_VAR
IF bExecute AND NOT bLastExecute THEN
    nErrId := PLATFORM_FILE_PUTS(hFile, sLine);
    bError := nErrId <> 0;
END_IF
bLastExecute := bExecute;
END_FUNCTION_BLOCK

FUNCTION_BLOCK FB_FileDelete
VAR_INPUT
    sNetId : T_AmsNetId;
    sPathName : T_MaxString;
    ePath : E_OpenPath := PATH_GENERIC;
    bExecute : BOOL;
    tTimeout : TIME := DEFAULT_ADS_TIMEOUT;
END_VAR
VAR_OUTPUT
    bBusy : BOOL;
    bError : BOOL;
    nErrId : UDINT;
END_VAR
VAR
    bLastExecute : BOOL;
END_VAR
IF bExecute AND NOT bLastExecute THEN
    nErrId := PLATFORM_FILE_DELETE(sPathName);
    bError := nErrId <> 0;
END_IF
bLastExecute := bExecute;
END_FUNCTION_BLOCK
