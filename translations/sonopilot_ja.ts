<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="ja">
<context>
    <name>BenchCommand</name>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="17"/>
        <source>Run a benchmark and print its figures.</source>
        <translation>ベンチマークを実行して結果の数値を表示します。</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="20"/>
        <source>name</source>
        <translation>名前</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="20"/>
        <source>The benchmark to run (see --list).</source>
        <translation>実行するベンチマーク（--list を参照）。</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="20"/>
        <source>NAME</source>
        <translation>名前</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="21"/>
        <source>List the benchmarks.</source>
        <translation>ベンチマークの一覧を表示します。</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="22"/>
        <source>Print the figures as one JSON object.</source>
        <translation>結果を 1 つの JSON オブジェクトとして表示します。</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="24"/>
        <source>s</source>
        <translation>秒</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="24"/>
        <source>Length of timed loops (default: the benchmark&apos;s own, see --list).</source>
        <translation>計時ループの長さ（既定値: ベンチマークごとの値、--list を参照）。</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="36"/>
        <source>give exactly one benchmark name, or --list</source>
        <translation>ベンチマーク名を 1 つだけ指定するか、--list を指定してください</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="40"/>
        <source>unknown benchmark &apos;%1&apos;</source>
        <translation>不明なベンチマーク &apos;%1&apos;</translation>
    </message>
    <message>
        <location filename="../app/cli/bench_command.cpp" line="47"/>
        <source>--seconds: &apos;%1&apos; is not a duration in (0, 3600]</source>
        <translation>--seconds: &apos;%1&apos; は (0, 3600] の範囲の時間ではありません</translation>
    </message>
</context>
<context>
    <name>ConfigCommand</name>
    <message>
        <location filename="../app/cli/config_command.cpp" line="30"/>
        <source>Print the effective configuration or its schema.</source>
        <translation>有効な設定、またはそのスキーマを表示します。</translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="35"/>
        <source>Print the effective configuration (defaults, user file, --config, --set).</source>
        <translation>有効な設定（既定値、ユーザーファイル、--config、--set）を表示します。</translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="37"/>
        <source>Print every key with its type, default and allowed values (Markdown table).</source>
        <translation>すべてのキーの型、既定値、許容値を表示します（Markdown の表）。</translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="42"/>
        <source>unexpected argument &apos;%1&apos;</source>
        <translation>予期しない引数 &apos;%1&apos;</translation>
    </message>
    <message>
        <location filename="../app/cli/config_command.cpp" line="56"/>
        <source>say what to do: --print or --schema</source>
        <translation>操作を指定してください: --print または --schema</translation>
    </message>
</context>
<context>
    <name>DetectCommand</name>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="114"/>
        <source>Analyse B-mode images: CCA section, LI/MA, intima score (one JSON line per image).</source>
        <translation>B モード画像を解析します: 総頸動脈断面、LI/MA、内膜スコア（画像ごとに JSON 1 行）。</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="118"/>
        <source>images</source>
        <translation>画像</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="118"/>
        <source>Image files to analyse.</source>
        <translation>解析する画像ファイル。</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="118"/>
        <source>IMAGE...</source>
        <translation>画像...</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="119"/>
        <source>Image area: auto, or x,y,w,h (default: ultrasound.roi).</source>
        <translation>画像領域: auto、または x,y,w,h（既定値: ultrasound.roi）。</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="119"/>
        <source>area</source>
        <translation>領域</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="121"/>
        <source>Pixel spacing in mm (default: ultrasound.spacing_mm).</source>
        <translation>画素間隔 (mm)（既定値: ultrasound.spacing_mm）。</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="121"/>
        <source>mm</source>
        <translation>mm</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="122"/>
        <source>Write an overlay PNG per image into &lt;dir&gt;.</source>
        <translation>画像ごとのオーバーレイ PNG を &lt;dir&gt; に書き出します。</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="122"/>
        <source>dir</source>
        <translation>ディレクトリ</translation>
    </message>
    <message>
        <location filename="../app/cli/detect_command.cpp" line="127"/>
        <source>give at least one image</source>
        <translation>画像を 1 つ以上指定してください</translation>
    </message>
</context>
<context>
    <name>Dispatcher</name>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="32"/>
        <source>unknown command &apos;%1&apos;</source>
        <translation>不明なコマンド &apos;%1&apos;</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="43"/>
        <source>command</source>
        <translation>コマンド</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="43"/>
        <source>one of: %1</source>
        <translation>次のいずれか: %1</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="91"/>
        <source>Show help for sonopilot or for a command.</source>
        <translation>sonopilot またはコマンドのヘルプを表示します。</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="92"/>
        <source>Print the version and exit.</source>
        <translation>バージョンを表示して終了します。</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="93"/>
        <source>Read configuration from &lt;file&gt;, over the user file.</source>
        <translation>&lt;file&gt; から設定を読み込みます（ユーザーファイルより優先）。</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="93"/>
        <source>file</source>
        <translation>ファイル</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="94"/>
        <source>Override one configuration key (repeatable).</source>
        <translation>設定キーを 1 つ上書きします（複数指定可）。</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="94"/>
        <source>key=value</source>
        <translation>キー=値</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="99"/>
        <source>Usage: sonopilot %1 [options]</source>
        <translation>使い方: sonopilot %1 [オプション]</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="102"/>
        <source>Sonopilot: robot-assisted carotid ultrasound console.</source>
        <translation>Sonopilot: ロボット支援頸動脈超音波コンソール。</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="103"/>
        <source>Usage: sonopilot [options] &lt;command&gt; [command options]</source>
        <translation>使い方: sonopilot [オプション] &lt;コマンド&gt; [コマンドのオプション]</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="104"/>
        <source>Commands:</source>
        <translation>コマンド:</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="108"/>
        <source>Run &apos;sonopilot &lt;command&gt; --help&apos; for a command&apos;s options.</source>
        <translation>コマンドのオプションは &apos;sonopilot &lt;コマンド&gt; --help&apos; で確認できます。</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="117"/>
        <source>Try &apos;sonopilot --help&apos;.</source>
        <translation>&apos;sonopilot --help&apos; を参照してください。</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="152"/>
        <source>Try &apos;sonopilot %1 --help&apos;.</source>
        <translation>&apos;sonopilot %1 --help&apos; を参照してください。</translation>
    </message>
    <message>
        <location filename="../app/cli/dispatcher.cpp" line="155"/>
        <source>error: %1</source>
        <translation>エラー: %1</translation>
    </message>
</context>
<context>
    <name>ScanCommand</name>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="54"/>
        <source>Run the autonomous probe sequence on virtual patients (headless), or merge shard outputs.</source>
        <translation>仮想患者で自律プローブシーケンスを実行します（ヘッドレス）。またはシャードの出力を統合します。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="59"/>
        <source>merge</source>
        <translation>merge</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="59"/>
        <source>merge FILE...: join the JSON lines of shards.</source>
        <translation>merge FILE...: シャードの JSON 行を統合します。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="60"/>
        <source>[merge FILE...]</source>
        <translation>[merge FILE...]</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="61"/>
        <source>Run without the console (the only mode of this command so far).</source>
        <translation>コンソールなしで実行します（現在このコマンドの唯一のモード）。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="63"/>
        <source>Subject or cohort file (default: a drawn cohort, see --count).</source>
        <translation>被験者またはコホートのファイル（既定: 生成したコホート、--count を参照）。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="63"/>
        <source>file</source>
        <translation>ファイル</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="64"/>
        <source>Without --subjects: subjects of the default cohort (1-10000).</source>
        <translation>--subjects なしの場合: 既定コホートの被験者数（1〜10000）。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="65"/>
        <source>N</source>
        <translation>N</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="66"/>
        <source>Without --subjects: draw a hard cohort.</source>
        <translation>--subjects なしの場合: 難しいコホートを生成します。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="67"/>
        <source>Run on the steady clock with the pipeline&apos;s threads (one subject at a time), not as fast as the CPU allows.</source>
        <translation>CPU の許す限り速くではなく、パイプラインのスレッドと定常クロックで実行します（一度に被験者 1 人）。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="69"/>
        <source>Press Stop this many seconds after Start.</source>
        <translation>開始からこの秒数後に停止を押します。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="69"/>
        <source>s</source>
        <translation>秒</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="71"/>
        <source>Seed of the drawn cohort, or a new speckle seed for every subject.</source>
        <translation>生成するコホートのシード、または各被験者の新しいスペックルのシード。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="71"/>
        <source>S</source>
        <translation>S</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="73"/>
        <source>Write each subject&apos;s transitions and frame results to DIR.</source>
        <translation>各被験者の状態遷移とフレーム結果を DIR に書き出します。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="73"/>
        <source>dir</source>
        <translation>ディレクトリ</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="74"/>
        <source>Run every N-th subject starting at K (0-based).</source>
        <translation>K 番目（0 始まり）から N 人おきに被験者を実行します。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="74"/>
        <source>K/N</source>
        <translation>K/N</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="77"/>
        <source>Subjects run at once (headless; default: the CPU&apos;s threads).</source>
        <translation>同時に実行する被験者数（ヘッドレス; 既定: CPU のスレッド数）。</translation>
    </message>
    <message>
        <location filename="../app/cli/scan_command.cpp" line="77"/>
        <source>n</source>
        <translation>n</translation>
    </message>
</context>
<context>
    <name>SelfCheckCommand</name>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="21"/>
        <source>Ask every device backend for its status.</source>
        <translation>すべてのデバイスバックエンドに状態を問い合わせます。</translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="24"/>
        <source>Print one JSON object per backend.</source>
        <translation>バックエンドごとに JSON オブジェクトを 1 つ表示します。</translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="25"/>
        <source>Fail (exit 1) unless every selected backend is ready.</source>
        <translation>選択されたバックエンドがすべて準備完了でなければ失敗します（終了コード 1）。</translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="30"/>
        <source>unexpected argument &apos;%1&apos;</source>
        <translation>予期しない引数 &apos;%1&apos;</translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="62"/>
        <source>* = selected by the configuration</source>
        <translation>* = 設定で選択されたもの</translation>
    </message>
    <message>
        <location filename="../app/cli/selfcheck_command.cpp" line="65"/>
        <source>selfcheck: a selected device backend is not ready</source>
        <translation>selfcheck: 選択されたデバイスバックエンドが準備完了ではありません</translation>
    </message>
</context>
<context>
    <name>SimulateCommand</name>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="33"/>
        <source>what</source>
        <translation>対象</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="38"/>
        <source>Number of subjects (1-100000).</source>
        <translation>被験者数（1〜100000）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="38"/>
        <source>N</source>
        <translation>N</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="39"/>
        <source>Random seed (non-negative integer).</source>
        <translation>乱数シード（0 以上の整数）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="39"/>
        <source>S</source>
        <translation>S</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="40"/>
        <source>Cohort file to write.</source>
        <translation>書き出すコホートファイル。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="40"/>
        <location filename="../app/cli/simulate_command.cpp" line="42"/>
        <source>file</source>
        <translation>ファイル</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="41"/>
        <source>Draw from the tails and add confounders and motion events.</source>
        <translation>分布の裾から生成し、紛らわしい構造と動きのイベントを加えます。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="42"/>
        <source>Subject or cohort file (frame: its first subject).</source>
        <translation>被験者またはコホートのファイル（frame: 最初の被験者）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="44"/>
        <source>Probe pose x,y,z,rx,ry,rz in mm and degrees, patient frame (default: over the CCA, normal to the skin, just touching).</source>
        <translation>プローブ姿勢 x,y,z,rx,ry,rz（mm と度、患者座標系。既定値: 総頸動脈の上で皮膚に垂直、接触した状態）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="46"/>
        <location filename="../app/cli/simulate_command.cpp" line="50"/>
        <source>pose</source>
        <translation>姿勢</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="47"/>
        <source>Time in seconds (pulsation, breathing, motion events).</source>
        <translation>時刻（秒。拍動、呼吸、動きのイベント）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="47"/>
        <source>s</source>
        <translation>秒</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="53"/>
        <source>rgbd: frames to write at 30 frames/s (1-10000).</source>
        <translation>rgbd: 書き出すフレーム数（30 フレーム/秒、1〜10000）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="54"/>
        <source>rgbd: lying (a ceiling camera) or sitting (a tripod camera).</source>
        <translation>rgbd: 仰臥位（天井カメラ）または座位（三脚カメラ）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="55"/>
        <source>posture</source>
        <translation>姿勢</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="57"/>
        <source>rgbd: other people crossing the scene (0-4).</source>
        <translation>rgbd: シーンを横切る他の人の数（0〜4）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="71"/>
        <source>say what to simulate: cohort, frame, sweep or rgbd</source>
        <translation>シミュレーション対象を指定してください: cohort、frame、sweep、rgbd のいずれか</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="176"/>
        <source>wrote %1 RGB-D frames to %2</source>
        <translation>%1 枚の RGB-D フレームを %2 に書き出しました</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="209"/>
        <source>rendered a strip of %1 frames: %2</source>
        <translation>%1 枚の画像を帯状に描画しました: %2</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="145"/>
        <source>rendered %1: contact %2%, indentation %3 mm, plane %4 mm from the CCA axis</source>
        <translation>%1 を描画しました: 接触 %2%、押し込み %3 mm、断面は総頸動脈の軸から %4 mm</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="84"/>
        <source>--out FILE is required</source>
        <translation>--out FILE が必要です</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="50"/>
        <source>sweep: the last pose x,y,z,rx,ry,rz (the first is --probe).</source>
        <translation>sweep: 最後の姿勢 x,y,z,rx,ry,rz（最初は --probe）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="29"/>
        <source>Virtual patients: write a cohort of subjects, or render B-mode frames.</source>
        <translation>仮想患者: 被験者のコホートを書き出すか、B モード画像を描画します。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="34"/>
        <source>cohort: draw subjects from the physiological ranges; frame: render one B-mode frame; sweep: a strip of frames along a path.</source>
        <translation>cohort: 生理学的範囲から被験者を生成します。frame: B モード画像を 1 枚描画します。sweep: 経路に沿った画像の帯。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="37"/>
        <source>cohort|frame|sweep</source>
        <translation>cohort|frame|sweep</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="51"/>
        <source>sweep: frames along the path (2-64).</source>
        <translation>sweep: 経路に沿った画像の枚数（2〜64）。</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="51"/>
        <location filename="../app/cli/simulate_command.cpp" line="53"/>
        <location filename="../app/cli/simulate_command.cpp" line="57"/>
        <source>n</source>
        <translation>n</translation>
    </message>
    <message>
        <location filename="../app/cli/simulate_command.cpp" line="96"/>
        <source>wrote %1 subjects to %2</source>
        <translation>%1 人の被験者を %2 に書き出しました</translation>
    </message>
</context>
</TS>
